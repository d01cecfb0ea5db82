//! Renders a few preview images into a folder (default `out/render-preview`).
//!
//! `cargo run -p inbetween-render --example preview --release -- OUT_DIR`

use geom::{DAffine3, DVec2, DVec3, Mesh};
use render::{
    Camera, DrawList, Line3Style, Material, Path2, RenderSettings, Shading, Shape2, SheetOptions,
    Wireframe, contact_sheet, render,
};

fn save(path: &std::path::Path, img: &geom::Raster) {
    image::save_buffer(path, &img.to_rgba8(), img.width(), img.height(), image::ColorType::Rgba8)
        .expect("write png");
}

fn main() {
    let dir =
        std::path::PathBuf::from(std::env::args().nth(1).unwrap_or("out/render-preview".into()));
    std::fs::create_dir_all(&dir).expect("create output dir");
    let cube = Mesh::unit_cube();
    let sphere = Mesh::icosphere(0.6, 3);
    let mut list = DrawList::new();
    list.mesh(
        &cube,
        DAffine3::from_translation(DVec3::new(-0.7, 0.0, 0.0)),
        Material::DEFAULT.with_color([0.9, 0.5, 0.3]).with_wireframe(Wireframe::DEFAULT),
    );
    list.mesh(
        &sphere,
        DAffine3::from_translation(DVec3::new(0.8, 0.0, 0.0)),
        Material::DEFAULT.with_color([0.4, 0.6, 0.9]).with_shading(Shading::Smooth),
    );
    let pts: Vec<DVec3> = (0..27)
        .map(|i| {
            DVec3::new((i / 9) as f64 - 1.0, ((i / 3) % 3) as f64 - 1.0, (i % 3) as f64 - 1.0) * 0.9
        })
        .collect();
    list.lattice(
        [3, 3, 3],
        &pts,
        Line3Style { color: [0.2, 0.9, 0.3], width: 1.5 },
        3.0,
        [1.0, 1.0, 0.2],
    );
    list.shape(Shape2::stroke(
        Path2::new().move_to(DVec2::new(20.0, 300.0)).cubic_to(
            DVec2::new(200.0, 200.0),
            DVec2::new(400.0, 380.0),
            DVec2::new(620.0, 280.0),
        ),
        [1.0, 1.0, 1.0, 0.8],
        3.0,
    ));
    list.shape(Shape2::text((10, 10), "FRAME 0001", [1.0, 1.0, 1.0, 1.0]));
    let cam = Camera::look_at(DVec3::new(2.5, 2.0, 4.0), DVec3::ZERO);
    let img = render(&list, &cam, &RenderSettings::DEFAULT).expect("render");
    save(&dir.join("scene.png"), &img);
    let bounds = cube.aabb();
    let mut frames = Vec::new();
    let mut labels = Vec::new();
    for i in 0..8 {
        let mut l = DrawList::new();
        l.mesh(&cube, DAffine3::IDENTITY, Material::DEFAULT.with_wireframe(Wireframe::DEFAULT));
        let cam = Camera::turntable(&bounds, i, 8, 40f64.to_radians(), 0.4);
        frames.push(render(&l, &cam, &RenderSettings::DEFAULT.with_size(96, 72)).expect("render"));
        labels.push(format!("{:04}", i + 1));
    }
    let sheet = contact_sheet(&frames, &labels, &SheetOptions::DEFAULT).expect("sheet");
    save(&dir.join("sheet.png"), &sheet);
}
