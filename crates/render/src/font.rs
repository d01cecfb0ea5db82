//! A tiny built-in 5 × 7 bitmap font for frame labels (no font files).
//!
//! Digits, upper-case letters (lower case is drawn as upper case), space and
//! `. , : - _ / ( ) # % = + ' ! ?`; anything else draws as a box. Each cell is 6 × 8 pixels
//! at scale 1 (one column and one row of spacing).

use geom::Raster;

/// Glyph rows, top to bottom; bit 4 is the leftmost column.
const GLYPHS: &[(char, [u8; 7])] = &[
    (' ', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000]),
    ('!', [0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00000, 0b00100]),
    ('#', [0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010]),
    ('%', [0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011]),
    ('\'', [0b00100, 0b00100, 0b01000, 0b00000, 0b00000, 0b00000, 0b00000]),
    ('(', [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010]),
    (')', [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000]),
    ('+', [0b00000, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0b00000]),
    (',', [0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b00100, 0b01000]),
    ('-', [0b00000, 0b00000, 0b00000, 0b11111, 0b00000, 0b00000, 0b00000]),
    ('.', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b01100]),
    ('/', [0b00000, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b00000]),
    ('0', [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110]),
    ('1', [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('2', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111]),
    ('3', [0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110]),
    ('4', [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010]),
    ('5', [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110]),
    ('6', [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110]),
    ('7', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000]),
    ('8', [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110]),
    ('9', [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100]),
    (':', [0b00000, 0b01100, 0b01100, 0b00000, 0b01100, 0b01100, 0b00000]),
    ('=', [0b00000, 0b00000, 0b11111, 0b00000, 0b11111, 0b00000, 0b00000]),
    ('?', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b00000, 0b00100]),
    ('A', [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('B', [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110]),
    ('C', [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('D', [0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100]),
    ('E', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111]),
    ('F', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('G', [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111]),
    ('H', [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('I', [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('J', [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('K', [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001]),
    ('L', [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111]),
    ('M', [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001]),
    ('N', [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001]),
    ('O', [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('P', [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('Q', [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101]),
    ('R', [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001]),
    ('S', [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110]),
    ('T', [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('U', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('V', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('W', [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010]),
    ('X', [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001]),
    ('Y', [0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100]),
    ('Z', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111]),
    ('_', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b11111]),
];

const BOX: [u8; 7] = [0b11111, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11111];

/// Glyph cell width at scale 1 (5 columns + 1 spacing).
pub const CELL_W: u32 = 6;
/// Glyph cell height at scale 1 (7 rows + 1 spacing).
pub const CELL_H: u32 = 8;

fn glyph(c: char) -> [u8; 7] {
    let c = c.to_ascii_uppercase();
    GLYPHS.binary_search_by(|(g, _)| g.cmp(&c)).map(|i| GLYPHS[i].1).unwrap_or(BOX)
}

/// Width in pixels of `text` drawn at `scale` (the last cell's spacing column included).
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * CELL_W * scale
}

/// Draws `text` with its first cell's top-left corner at `at`, compositing `color` (sRGB RGBA,
/// straight alpha) source-over in sRGB. Parts outside the raster are clipped.
pub fn draw_text(raster: &mut Raster, at: (i32, i32), text: &str, color: [f32; 4], scale: u32) {
    let s = scale.max(1) as i32;
    let a = color[3].clamp(0.0, 1.0);
    for (ci, ch) in text.chars().enumerate() {
        let rows = glyph(ch);
        let ox = at.0 + ci as i32 * CELL_W as i32 * s;
        for (ry, bits) in rows.iter().enumerate() {
            for rx in 0..5 {
                if bits & (0b10000 >> rx) == 0 {
                    continue;
                }
                for dy in 0..s {
                    for dx in 0..s {
                        let x = ox + rx * s + dx;
                        let y = at.1 + ry as i32 * s + dy;
                        if x < 0 || y < 0 {
                            continue;
                        }
                        if let Some(p) = raster.get(x as u32, y as u32) {
                            let out_a = a + p[3] * (1.0 - a);
                            let mix = |c: f32, d: f32| {
                                if out_a > 0.0 {
                                    (c * a + d * p[3] * (1.0 - a)) / out_a
                                } else {
                                    0.0
                                }
                            };
                            raster.set(
                                x as u32,
                                y as u32,
                                [
                                    mix(color[0], p[0]),
                                    mix(color[1], p[1]),
                                    mix(color[2], p[2]),
                                    out_a,
                                ],
                            );
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_table_is_sorted_and_glyphs_fit_five_columns() {
        assert!(GLYPHS.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(GLYPHS.iter().all(|(_, rows)| rows.iter().all(|r| *r < 32)));
        assert_eq!(glyph('a'), glyph('A'));
        assert_eq!(glyph('\u{263A}'), BOX);
    }

    #[test]
    fn text_draws_exact_pixels_of_the_glyph() {
        let mut r = Raster::new(20, 10, [0.0, 0.0, 0.0, 1.0]).unwrap();
        draw_text(&mut r, (1, 1), "1", [1.0, 1.0, 1.0, 1.0], 1);
        // '1' = 00100 01100 00100 ... 01110: count of lit pixels is 1+2+1+1+1+1+3 = 10.
        let lit = r.pixels().iter().filter(|p| p[0] == 1.0).count();
        assert_eq!(lit, 10);
        assert_eq!(r.get(3, 1).unwrap()[0], 1.0); // top of the stem
        assert_eq!(r.get(1, 1).unwrap()[0], 0.0);
        assert_eq!(text_width("12", 2), 24);
    }
}
