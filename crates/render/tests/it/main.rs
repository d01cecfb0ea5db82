//! Integration tests of inbetween-render: goldens from the independent ray-casting reference
//! (`tests/reference/render_ref.py`) and analytic checks (projected areas, silhouettes,
//! shading formula, depth order, determinism across thread counts).

use geom::{DAffine3, DVec2, DVec3, Mesh, Raster, linear_to_srgb, srgb_to_linear};
use render::{
    Camera, Cap, DrawList, Join, Line3Style, Material, Path2, RenderError, RenderSettings, Shading,
    Shape2, SheetOptions, Wireframe, contact_sheet, render,
};
use std::path::PathBuf;

/// Per-channel tolerance against the reference, in 8-bit steps: the reference computes in
/// f64 and the renderer in f32 with a table for sRGB encoding, so values may differ by one
/// step after rounding; 2 leaves room for a second rounding.
const GOLDEN_TOL: i32 = 2;

fn golden(name: &str) -> PathBuf {
    test_support::golden_path(env!("CARGO_MANIFEST_DIR"), name)
}

fn load(name: &str) -> image::RgbaImage {
    image::open(golden(name)).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgba8()
}

/// Compares with the golden `name.png`, skipping pixels marked in `name.unstable.png`
/// (the reference's value changes when the sample point moves by 1/100 px).
fn check_golden(name: &str, img: &Raster) {
    let actual = img.to_rgba8();
    let expected = load(&format!("{name}.png"));
    let unstable = image::open(golden(&format!("{name}.unstable.png"))).unwrap().to_luma8();
    assert_eq!((expected.width(), expected.height()), (img.width(), img.height()));
    let mut bad = Vec::new();
    let mut skipped = 0;
    for (k, (e, u)) in expected.pixels().zip(unstable.pixels()).enumerate() {
        if u.0[0] > 0 {
            skipped += 1;
            continue;
        }
        let a = &actual[4 * k..4 * k + 4];
        if (0..4).any(|c| (a[c] as i32 - e.0[c] as i32).abs() > GOLDEN_TOL) {
            bad.push((k as u32 % img.width(), k as u32 / img.width(), a.to_vec(), e.0));
        }
    }
    if !bad.is_empty() {
        let out = test_support::actual_path(&golden(&format!("{name}.png")));
        image::save_buffer(&out, &actual, img.width(), img.height(), image::ColorType::Rgba8)
            .unwrap();
        panic!(
            "{name}: {} pixels differ by more than {GOLDEN_TOL} (first: {:?}); {skipped} skipped; \
             actual written to {}",
            bad.len(),
            &bad[..bad.len().min(5)],
            out.display()
        );
    }
    // At most 1/16 of the image may sit on edges.
    assert!(skipped < 256, "{name}: too many unstable pixels ({skipped})");
}

fn settings64() -> RenderSettings {
    RenderSettings::DEFAULT
        .with_size(64, 64)
        .with_supersample(1)
        .with_background([0.2, 0.2, 0.25, 1.0])
}

/// The UV sphere of the reference script: north pole, `rings − 1` rings of `segments`
/// vertices from the top, south pole; triangles at the poles, quads between.
fn uv_sphere(radius: f64, segments: u32, rings: u32) -> Mesh {
    use std::f64::consts::PI;
    let mut pos = vec![DVec3::new(0.0, radius, 0.0)];
    for r in 1..rings {
        let phi = PI * r as f64 / rings as f64;
        for s in 0..segments {
            let th = 2.0 * PI * s as f64 / segments as f64;
            pos.push(DVec3::new(
                radius * phi.sin() * th.cos(),
                radius * phi.cos(),
                -radius * phi.sin() * th.sin(),
            ));
        }
    }
    pos.push(DVec3::new(0.0, -radius, 0.0));
    let south = pos.len() as u32 - 1;
    let ring = |r: u32, s: u32| 1 + (r - 1) * segments + (s % segments);
    let mut polys: Vec<Vec<u32>> = Vec::new();
    for s in 0..segments {
        polys.push(vec![0, ring(1, s), ring(1, s + 1)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            polys.push(vec![ring(r, s), ring(r + 1, s), ring(r + 1, s + 1), ring(r, s + 1)]);
        }
    }
    for s in 0..segments {
        polys.push(vec![south, ring(rings - 1, s + 1), ring(rings - 1, s)]);
    }
    Mesh::from_polygons(pos, &polys).unwrap()
}

fn lattice_points() -> Vec<DVec3> {
    let mut pts = Vec::new();
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                let (x, y, z) = ((a - 1) as f64 * 0.8, (b - 1) as f64 * 0.8, (c - 1) as f64 * 0.8);
                let tw = 0.25 * y;
                pts.push(DVec3::new(x * tw.cos() - z * tw.sin(), y, x * tw.sin() + z * tw.cos()));
            }
        }
    }
    pts
}

#[test]
fn golden_shaded_cube_matches_ray_cast_reference() {
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(&cube, DAffine3::IDENTITY, Material::DEFAULT.with_color([0.8, 0.5, 0.3]));
    let cam = Camera::look_at(DVec3::new(1.8, 1.4, 2.6), DVec3::ZERO);
    check_golden("shaded_cube", &render(&list, &cam, &settings64()).unwrap());
}

#[test]
fn golden_wire_sphere_matches_ray_cast_reference() {
    let sphere = uv_sphere(1.0, 12, 8);
    let mut list = DrawList::new();
    let wire = Wireframe { color: [0.05, 0.05, 0.05], width: 1.0 };
    list.mesh(
        &sphere,
        DAffine3::IDENTITY,
        Material::DEFAULT.with_color([0.5, 0.7, 0.9]).with_wireframe(wire),
    );
    let cam = Camera::look_at(DVec3::new(0.0, 0.8, 3.5), DVec3::ZERO);
    check_golden("wire_sphere", &render(&list, &cam, &settings64()).unwrap());
}

#[test]
fn golden_lattice_cage_matches_ray_cast_reference() {
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(
        &cube,
        DAffine3::from_scale(DVec3::splat(0.9)),
        Material::DEFAULT.with_color([0.7; 3]),
    );
    let style = Line3Style { color: [0.2, 0.9, 0.3], width: 1.0 };
    list.lattice([3, 3, 3], &lattice_points(), style, 1.6, [1.0, 0.9, 0.1]);
    let cam = Camera::look_at(DVec3::new(2.2, 1.6, 3.0), DVec3::ZERO);
    check_golden("lattice_cage", &render(&list, &cam, &settings64()).unwrap());
}

#[test]
fn golden_strokes_2d_match_point_sampling_reference() {
    let mut img = Raster::new(64, 64, [1.0, 1.0, 1.0, 1.0]).unwrap();
    let v = DVec2::new;
    let fill = |path, color: [f32; 3], even_odd| Shape2::Fill {
        path,
        color: [color[0], color[1], color[2], 1.0],
        even_odd,
        anti_alias: false,
    };
    let star: Vec<DVec2> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * 2.0 * k as f64 / 5.0;
            v(16.0 + 13.0 * a.sin(), 44.0 - 13.0 * a.cos())
        })
        .collect();
    let stroke = |path, color: [f32; 3], width| Shape2::Stroke {
        path,
        color: [color[0], color[1], color[2], 1.0],
        width,
        cap: Cap::Round,
        join: Join::Round,
        anti_alias: false,
    };
    let shapes = vec![
        fill(Path2::rect(v(4.0, 4.0), v(20.0, 12.0)), [0.2, 0.4, 0.9], false),
        fill(Path2::circle(v(46.3, 14.7), 10.4), [0.9, 0.3, 0.2], false),
        fill(Path2::polyline(&star, true), [0.1, 0.6, 0.3], true),
        stroke(
            Path2::polyline(&[v(34.2, 56.3), v(44.6, 36.1), v(52.3, 52.7), v(60.1, 30.4)], false),
            [0.1, 0.1, 0.1],
            3.2,
        ),
        stroke(
            Path2::new().move_to(v(3.3, 30.2)).cubic_to(
                v(20.1, 20.4),
                v(40.7, 40.3),
                v(61.2, 25.6),
            ),
            [0.6, 0.2, 0.7],
            2.4,
        ),
    ];
    render::draw_shapes(&mut img, &shapes).unwrap();
    check_golden("strokes_2d", &img);
}

/// A square `[−½, ½]²` in the plane z = 0 facing a camera on the +Z axis.
fn facing_square() -> Mesh {
    Mesh::from_polygons(
        vec![
            DVec3::new(-0.5, -0.5, 0.0),
            DVec3::new(0.5, -0.5, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(-0.5, 0.5, 0.0),
        ],
        &[[0u32, 1, 2, 3]],
    )
    .unwrap()
}

fn coverage(img: &Raster) -> f64 {
    img.pixels().iter().map(|p| p[3] as f64).sum()
}

#[test]
fn projected_square_coverage_equals_analytic_area() {
    // Side s = 1 at distance D: s_px = s · (H/2) / (D · tan(fov/2)).
    let sq = facing_square();
    let mut list = DrawList::new();
    let rot = DAffine3::from_rotation_z(0.3);
    list.mesh(&sq, rot, Material::DEFAULT);
    let (w, h) = (160u32, 120u32);
    let d = 3.0;
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, d), DVec3::ZERO);
    let side = 0.5 * h as f64 / (d * (0.5 * cam.fov_y).tan());
    let area = side * side;
    let perimeter = 4.0 * side;
    for ss in [1, 4] {
        let s = RenderSettings::DEFAULT
            .with_size(w, h)
            .with_supersample(ss)
            .with_background([0.0, 0.0, 0.0, 0.0]);
        let img = render(&list, &cam, &s).unwrap();
        let got = coverage(&img);
        // Point sampling misses at most half a pixel along the perimeter on either side;
        // s × s supersampling divides that by s.
        let tol = 0.5 * perimeter / ss as f64;
        assert!((got - area).abs() <= tol, "ss {ss}: coverage {got}, analytic {area}, tol {tol}");
        if ss == 4 {
            // Much closer than the bound for a rotated square (errors cancel along edges).
            assert!((got - area).abs() < 0.02 * area, "ss 4: {got} vs {area}");
        }
    }
}

#[test]
fn sphere_silhouette_is_the_analytic_circle() {
    // A sphere of radius R at distance D has a silhouette of angular radius asin(R/D):
    // r_px = tan(asin(R/D)) · (H/2) / tan(fov/2). The icosphere is inscribed, so its
    // silhouette lies between the circle through its vertices' distance (R·cos of half the
    // edge angle) and the circle.
    let sphere = Mesh::icosphere(1.0, 4);
    let mut list = DrawList::new();
    list.mesh(&sphere, DAffine3::IDENTITY, Material::DEFAULT);
    let (w, h, d) = (128u32, 128u32, 4.0);
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, d), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(w, h).with_supersample(1).with_background([0.0; 4]);
    let img = render(&list, &cam, &s).unwrap();
    let k = 0.5 * h as f64 / (0.5 * cam.fov_y).tan();
    let r_px = (1.0f64 / d).asin().tan() * k;
    let inner = r_px * 0.995 - 0.75; // subdivision-4 icosphere: faces within 0.5 % of R
    let outer = r_px + 0.75;
    for y in 0..h {
        for x in 0..w {
            let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5) - DVec2::new(64.0, 64.0);
            let covered = img.get(x, y).unwrap()[3] > 0.0;
            if c.length() < inner {
                assert!(covered, "({x}, {y}) inside the silhouette is not covered");
            }
            if c.length() > outer {
                assert!(!covered, "({x}, {y}) outside the silhouette is covered");
            }
        }
    }
}

/// The documented shading formula for a normal in view space.
fn formula(albedo: f32, n: DVec3) -> f32 {
    let l = render::Lights::DEFAULT;
    let k = l.ambient
        + l.key.intensity * n.dot(l.key.direction.normalize()).max(0.0)
        + l.fill.intensity * n.dot(l.fill.direction.normalize()).max(0.0);
    linear_to_srgb((srgb_to_linear(albedo) as f64 * k).clamp(0.0, 1.0) as f32)
}

#[test]
fn flat_colour_equals_the_shading_formula() {
    // A camera on +Z looking at the square: its normal in view space is +Z.
    let sq = facing_square();
    let mut list = DrawList::new();
    list.mesh(&sq, DAffine3::IDENTITY, Material::DEFAULT.with_color([0.6, 0.6, 0.6]));
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(32, 32).with_supersample(1);
    let img = render(&list, &cam, &s).unwrap();
    let expected = formula(0.6, DVec3::Z);
    test_support::assert_close!(img.get(16, 16).unwrap()[0], expected, 1e-4);
    // Seen from behind, the face is lit with its normal flipped: the same colour.
    let back = Camera::look_at(DVec3::new(0.0, 0.0, -3.0), DVec3::ZERO);
    let img = render(&list, &back, &s).unwrap();
    test_support::assert_close!(img.get(16, 16).unwrap()[0], expected, 1e-4);
    // With back-face culling it disappears.
    let mut culled = DrawList::new();
    let mat = Material { cull_back_faces: true, ..Material::DEFAULT };
    culled.mesh(&sq, DAffine3::IDENTITY, mat);
    let img = render(&culled, &back, &s).unwrap();
    assert_eq!(img.get(16, 16).unwrap(), s.background);
}

#[test]
fn smooth_shading_matches_the_analytic_sphere_normal() {
    // Per-pixel normals interpolated from a fine icosphere agree with the exact sphere normal
    // at the ray hit of each pixel centre.
    let sphere = Mesh::icosphere(1.0, 5);
    let mut list = DrawList::new();
    list.mesh(&sphere, DAffine3::IDENTITY, Material::DEFAULT.with_shading(Shading::Smooth));
    let d = 4.0;
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, d), DVec3::ZERO);
    let (w, h) = (64u32, 64u32);
    let s = RenderSettings::DEFAULT.with_size(w, h).with_supersample(1);
    let img = render(&list, &cam, &s).unwrap();
    let t = (0.5 * cam.fov_y).tan();
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let xn = 2.0 * (x as f64 + 0.5) / w as f64 - 1.0;
            let yn = 1.0 - 2.0 * (y as f64 + 0.5) / h as f64;
            let dir = DVec3::new(xn * t, yn * t, -1.0).normalize();
            let o = DVec3::new(0.0, 0.0, d);
            // |o + s·dir|² = 1
            let b = o.dot(dir);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc < 0.05 {
                continue; // stay clear of the silhouette
            }
            let n = (o + dir * (-b - disc.sqrt())).normalize();
            let expected = formula(0.8, n);
            test_support::assert_close!(img.get(x, y).unwrap()[0], expected, 0.01, "at ({x}, {y})");
            checked += 1;
        }
    }
    assert!(checked > 300);
}

#[test]
fn nearer_surface_wins_whatever_the_order() {
    let sq = facing_square();
    let near = DAffine3::from_translation(DVec3::new(0.2, 0.0, 0.5));
    let far = DAffine3::IDENTITY;
    let red = Material::DEFAULT.with_color([1.0, 0.0, 0.0]);
    let blue = Material::DEFAULT.with_color([0.0, 0.0, 1.0]);
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(40, 40).with_supersample(1);
    for near_first in [true, false] {
        let mut list = DrawList::new();
        if near_first {
            list.mesh(&sq, near, red).mesh(&sq, far, blue);
        } else {
            list.mesh(&sq, far, blue).mesh(&sq, near, red);
        }
        let img = render(&list, &cam, &s).unwrap();
        let c = img.get(22, 20).unwrap();
        assert!(c[0] > 0.5 && c[2] < 0.1, "near_first {near_first}: {c:?}");
    }
}

#[test]
fn lines_and_points_are_depth_tested() {
    let sq = facing_square();
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(40, 40).with_supersample(1);
    let green = [0.0, 1.0, 0.0];
    for (z, visible) in [(0.3, true), (-0.3, false)] {
        let mut list = DrawList::new();
        list.mesh(&sq, DAffine3::IDENTITY, Material::DEFAULT);
        list.line(DVec3::new(-0.3, 0.0, z), DVec3::new(0.3, 0.0, z), green, 2.0);
        list.point(DVec3::new(0.0, 0.3, z), green, 2.0);
        let img = render(&list, &cam, &s).unwrap();
        let on_line = img.get(20, 20).unwrap();
        let on_point = img.get(20, 15).unwrap(); // y = 0.3 in front of z = 0: above the centre
        for c in [on_line, on_point] {
            assert_eq!(c[1] > 0.999 && c[0] == 0.0, visible, "z {z}: {c:?}");
        }
    }
}

#[test]
fn camera_inside_a_box_sees_walls_everywhere() {
    // Near-plane clipping: every pixel sees one of the six inner walls.
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(&cube, DAffine3::from_scale(DVec3::splat(4.0)), Material::DEFAULT);
    let cam = Camera::look_at(DVec3::new(0.3, 0.2, 0.1), DVec3::new(1.0, 0.5, -2.0))
        .with_fov_y(100f64.to_radians());
    let s = RenderSettings::DEFAULT.with_size(48, 32).with_supersample(1).with_background([0.0; 4]);
    let img = render(&list, &cam, &s).unwrap();
    assert!(img.pixels().iter().all(|p| p[3] == 1.0));
}

#[test]
fn output_is_identical_at_any_thread_count() {
    let torus = Mesh::torus(1.0, 0.35, 48, 24);
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(&torus, DAffine3::IDENTITY, Material::DEFAULT.with_shading(Shading::Smooth));
    list.mesh(
        &cube,
        DAffine3::from_translation(DVec3::new(0.0, 0.6, 0.0)),
        Material::DEFAULT.with_wireframe(Wireframe::DEFAULT),
    );
    list.lattice(
        [3, 3, 3],
        &lattice_points(),
        Line3Style { color: [0.1, 0.9, 0.2], width: 1.5 },
        2.5,
        [1.0, 1.0, 0.0],
    );
    list.shape(Shape2::stroke(
        Path2::new()
            .move_to(DVec2::new(5.0, 90.0))
            .quad_to(DVec2::new(60.0, 10.0), DVec2::new(150.0, 80.0)),
        [1.0, 1.0, 1.0, 0.7],
        2.0,
    ));
    let cam = Camera::look_at(DVec3::new(1.5, 2.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(160, 100).with_supersample(3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&list, &cam, &s).unwrap().to_rgba8())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn supersampling_antialiases_edges() {
    let sq = facing_square();
    let mut list = DrawList::new();
    list.mesh(&sq, DAffine3::from_rotation_z(0.4), Material::DEFAULT);
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(48, 48).with_background([0.0; 4]);
    let hard = render(&list, &cam, &s.with_supersample(1)).unwrap();
    let soft = render(&list, &cam, &s.with_supersample(4)).unwrap();
    let partial = |r: &Raster| r.pixels().iter().filter(|p| p[3] > 0.0 && p[3] < 1.0).count();
    assert_eq!(partial(&hard), 0);
    assert!(partial(&soft) > 40, "{}", partial(&soft));
}

#[test]
fn contact_sheet_places_tiles_and_labels() {
    let red = Raster::new(10, 6, [1.0, 0.0, 0.0, 1.0]).unwrap();
    let blue = Raster::new(10, 6, [0.0, 0.0, 1.0, 1.0]).unwrap();
    let frames = vec![red.clone(), blue.clone(), red];
    let labels: Vec<String> = vec!["1".into(), "2".into(), "3".into()];
    let o = SheetOptions::DEFAULT.with_columns(2);
    let sheet = contact_sheet(&frames, &labels, &o).unwrap();
    // p = 4, label band 8 + 2: width 4 + 2·14 = 32, height 4 + 2·(6 + 10 + 4) = 44.
    assert_eq!((sheet.width(), sheet.height()), (32, 44));
    assert_eq!(sheet.get(4, 4).unwrap(), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(sheet.get(18, 4).unwrap(), [0.0, 0.0, 1.0, 1.0]);
    assert_eq!(sheet.get(4, 24).unwrap(), [1.0, 0.0, 0.0, 1.0]);
    // Some label pixel is lit under the first tile.
    let lit = (12..20).any(|y| (4..14).any(|x| sheet.get(x, y).unwrap()[0] > 0.8));
    assert!(lit);
    let mismatch = vec![Raster::new(2, 2, [0.0; 4]).unwrap(), Raster::new(3, 2, [0.0; 4]).unwrap()];
    assert_eq!(
        contact_sheet(&mismatch, &[], &o),
        Err(RenderError::FrameSizeMismatch { index: 1, expected: (2, 2), got: (3, 2) })
    );
    assert_eq!(contact_sheet(&[], &[], &o), Err(RenderError::NoFrames));
}

#[test]
fn turntable_orbits_at_constant_distance() {
    let b = Mesh::unit_cube().aabb();
    let c0 = Camera::turntable(&b, 0, 24, 0.7, 0.3);
    let c6 = Camera::turntable(&b, 6, 24, 0.7, 0.3);
    test_support::assert_close!(c0.position.length(), c6.position.length(), 1e-12);
    // A quarter turn from +Z, counter-clockwise seen from above, goes to +X.
    assert!(c0.position.z > 0.0 && c0.position.x.abs() < 1e-12);
    assert!(c6.position.x > 0.0 && c6.position.z.abs() < 1e-9);
    assert!(c0.validate().is_ok());
}

#[test]
fn bad_input_is_reported() {
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(&cube, DAffine3::IDENTITY, Material::DEFAULT);
    let cam = Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO);
    let s = RenderSettings::DEFAULT.with_size(8, 8);
    assert!(matches!(
        render(&list, &Camera { fov_y: 0.0, ..cam }, &s),
        Err(RenderError::BadCamera { .. })
    ));
    assert!(matches!(
        render(&list, &Camera::look_at(DVec3::ZERO, DVec3::ZERO), &s),
        Err(RenderError::BadCamera { .. })
    ));
    assert!(matches!(
        render(&list, &Camera::look_at(DVec3::Y, DVec3::ZERO), &s),
        Err(RenderError::BadCamera { .. })
    ));
    assert_eq!(
        render(&list, &cam, &s.with_size(0, 8)).unwrap_err(),
        RenderError::BadImageSize { width: 0, height: 8 }
    );
    assert_eq!(
        render(&list, &cam, &s.with_supersample(9)).unwrap_err(),
        RenderError::BadSupersample { factor: 9 }
    );
    let mut broken = cube.clone();
    broken.positions[3].x = f64::NAN;
    let mut bl = DrawList::new();
    bl.mesh(&cube, DAffine3::IDENTITY, Material::DEFAULT).mesh(
        &broken,
        DAffine3::IDENTITY,
        Material::DEFAULT,
    );
    let e = render(&bl, &cam, &s).unwrap_err();
    assert_eq!(e, RenderError::NonFiniteVertex { mesh: 1, vertex: 3 });
    assert_eq!(e.to_string(), "mesh 1: vertex 3 is not finite");
}

#[test]
fn antialiased_fills_cover_their_analytic_area() {
    // Coverage (alpha over a transparent background) sums to the shape's area.
    let mut img = Raster::new(64, 64, [0.0; 4]).unwrap();
    let (c, r) = (DVec2::new(31.3, 30.8), 17.2);
    render::draw_shapes(&mut img, &[Shape2::fill(Path2::circle(c, r), [1.0; 4])]).unwrap();
    let area = std::f64::consts::PI * r * r;
    let got = coverage(&img);
    // tiny-skia flattens the curve into chords that lie inside it (measured here: 0.6 % less
    // area, an average of 0.05 px along the rim), plus 8-bit alpha quantisation.
    assert!((got - area).abs() < 0.01 * area, "{got} vs {area}");
    let mut img = Raster::new(64, 64, [0.0; 4]).unwrap();
    let line = Path2::polyline(&[DVec2::new(10.2, 12.7), DVec2::new(50.9, 40.1)], false);
    let stroke = Shape2::Stroke {
        path: line,
        color: [1.0; 4],
        width: 3.0,
        cap: Cap::Butt,
        join: Join::Miter,
        anti_alias: true,
    };
    render::draw_shapes(&mut img, &[stroke]).unwrap();
    let len = DVec2::new(40.7, 27.4).length();
    let got = coverage(&img);
    assert!((got - 3.0 * len).abs() < 0.01 * 3.0 * len, "{got} vs {}", 3.0 * len);
}

#[test]
fn turntable_shows_the_cube_symmetry() {
    // A cube has a 4-fold symmetry about Y and the default lights turn with the camera, so
    // frames a quarter turn apart look the same (up to edge pixels), an eighth apart do not.
    let cube = Mesh::unit_cube();
    let mut list = DrawList::new();
    list.mesh(&cube, DAffine3::from_rotation_y(0.3), Material::DEFAULT);
    let s = RenderSettings::DEFAULT.with_size(48, 36).with_supersample(1);
    let frames = render::turntable(&list, 8, 0.7, 0.3, &s, false).unwrap();
    assert_eq!(frames.len(), 8);
    let differing = |a: &Raster, b: &Raster| {
        a.pixels()
            .iter()
            .zip(b.pixels())
            .filter(|(p, q)| (0..3).any(|c| (p[c] - q[c]).abs() > 0.02))
            .count()
    };
    assert!(differing(&frames[0], &frames[2]) <= 8, "{}", differing(&frames[0], &frames[2]));
    assert!(differing(&frames[0], &frames[1]) > 50);
    let labelled = render::turntable(&list, 2, 0.7, 0.3, &s, true).unwrap();
    assert_ne!(labelled[0], frames[0]);
}
