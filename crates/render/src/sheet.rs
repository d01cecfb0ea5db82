//! Contact sheets: a grid of frames, each with a label burned in below it.

use crate::RenderError;
use crate::font::{CELL_H, draw_text, text_width};
use geom::Raster;

/// Layout of a contact sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetOptions {
    /// Tiles per row (at least 1).
    pub columns: u32,
    /// Gap between tiles and around the sheet, in pixels.
    pub padding: u32,
    /// Label font scale (0: no labels).
    pub label_scale: u32,
    /// Sheet background, sRGB RGBA.
    pub background: [f32; 4],
    /// Label colour, sRGB RGBA.
    pub label_color: [f32; 4],
}

impl SheetOptions {
    /// 4 columns, 4 px padding, labels at scale 1, dark background, light labels.
    pub const DEFAULT: SheetOptions = SheetOptions {
        columns: 4,
        padding: 4,
        label_scale: 1,
        background: [0.1, 0.1, 0.1, 1.0],
        label_color: [0.9, 0.9, 0.9, 1.0],
    };

    /// With another column count.
    pub fn with_columns(self, columns: u32) -> SheetOptions {
        SheetOptions { columns, ..self }
    }
}

/// Lays `frames` (all the same size) out row by row, left to right, label `labels[i]` centred
/// under frame `i` (labels may be fewer than frames).
///
/// Tile `i` has its top-left corner at
/// `(p + (i mod c)·(w + p), p + ⌊i / c⌋·(h + l + p))` with `p` the padding, `c` the columns and
/// `l = 8·label_scale + 2` (0 without labels) the label band under each tile.
pub fn contact_sheet(
    frames: &[Raster],
    labels: &[String],
    options: &SheetOptions,
) -> Result<Raster, RenderError> {
    let first = frames.first().ok_or(RenderError::NoFrames)?;
    let (w, h) = (first.width(), first.height());
    if let Some(i) = frames.iter().position(|f| f.width() != w || f.height() != h) {
        return Err(RenderError::FrameSizeMismatch {
            index: i,
            expected: (w, h),
            got: (frames[i].width(), frames[i].height()),
        });
    }
    let c = options.columns.max(1).min(frames.len() as u32);
    let rows = (frames.len() as u32).div_ceil(c);
    let p = options.padding;
    let label_h = if options.label_scale > 0 { CELL_H * options.label_scale + 2 } else { 0 };
    let sheet_w = p + c * (w + p);
    let sheet_h = p + rows * (h + label_h + p);
    let mut sheet = Raster::new(sheet_w, sheet_h, options.background)
        .map_err(|_| RenderError::BadImageSize { width: sheet_w, height: sheet_h })?;
    for (i, f) in frames.iter().enumerate() {
        let (col, row) = (i as u32 % c, i as u32 / c);
        let ox = p + col * (w + p);
        let oy = p + row * (h + label_h + p);
        for y in 0..h {
            for (x, px) in f.row(y).iter().enumerate() {
                sheet.set(ox + x as u32, oy + y, *px);
            }
        }
        if let (Some(label), true) = (labels.get(i), options.label_scale > 0) {
            let tw = text_width(label, options.label_scale) as i32;
            let lx = ox as i32 + (w as i32 - tw) / 2;
            draw_text(
                &mut sheet,
                (lx, (oy + h + 2) as i32),
                label,
                options.label_color,
                options.label_scale,
            );
        }
    }
    Ok(sheet)
}

/// Renders a turntable: `n` frames with [`Camera::turntable`](crate::Camera::turntable)
/// around the bounds of `list`'s meshes (in world space), `fov_y` and `elevation` in radians,
/// each frame labelled with its 1-based number (`0001`, …) in the top-left corner when
/// `label` is set. The same [`Renderer`](crate::Renderer) is reused for every frame.
pub fn turntable(
    list: &crate::DrawList<'_>,
    n: u32,
    fov_y: f64,
    elevation: f64,
    settings: &crate::RenderSettings,
    label: bool,
) -> Result<Vec<Raster>, RenderError> {
    let mut bounds = geom::Aabb::EMPTY;
    for m in &list.meshes {
        for p in &m.mesh.positions {
            bounds = bounds.grow(m.transform.transform_point3(*p));
        }
    }
    for l in &list.lines {
        bounds = bounds.grow(l.a).grow(l.b);
    }
    for p in &list.points {
        bounds = bounds.grow(p.p);
    }
    if bounds.is_empty() {
        bounds = geom::Aabb { min: geom::DVec3::splat(-0.5), max: geom::DVec3::splat(0.5) };
    }
    let mut renderer = crate::Renderer::new();
    (0..n)
        .map(|i| {
            let cam = crate::Camera::turntable(&bounds, i, n, fov_y, elevation);
            let mut img = renderer.render(list, &cam, settings)?;
            if label {
                draw_text(&mut img, (3, 3), &format!("{:04}", i + 1), [1.0, 1.0, 1.0, 1.0], 1);
            }
            Ok(img)
        })
        .collect()
}
