//! Previews of evaluated scene frames ([`scene::Frame`]): every object with geometry drawn with
//! its world matrix, seen by the scene's active camera, at the scene's image size and
//! background.

use crate::{
    Camera, DrawList, Lights, Material, RenderError, RenderSettings, Renderer, Shading, Wireframe,
};
use geom::{Aabb, DAffine3, DVec3, Raster, linear_to_srgb};

/// How scene frames are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameStyle {
    /// Supersampling factor (1 to 8).
    pub supersample: u32,
    /// Flat or smooth shading.
    pub shading: Shading,
    /// Edges over the surfaces.
    pub wireframe: Option<Wireframe>,
    /// Lights.
    pub lights: Lights,
    /// Image size instead of the scene's (None: the scene's `image_size`).
    pub size: Option<(u32, u32)>,
}

impl FrameStyle {
    /// 2 × 2 supersampling, smooth shading, no wireframe, default lights, the scene's size.
    pub const DEFAULT: FrameStyle = FrameStyle {
        supersample: 2,
        shading: Shading::Smooth,
        wireframe: None,
        lights: Lights::DEFAULT,
        size: None,
    };
}

/// Object colours (sRGB), by object index modulo the list: muted, distinguishable hues.
pub const PALETTE: [[f32; 3]; 8] = [
    [0.85, 0.55, 0.35],
    [0.40, 0.62, 0.88],
    [0.55, 0.78, 0.45],
    [0.88, 0.78, 0.38],
    [0.70, 0.50, 0.80],
    [0.45, 0.78, 0.78],
    [0.88, 0.48, 0.55],
    [0.75, 0.75, 0.75],
];

/// The camera of a frame: the scene's active camera (eye, the view matrix's −Z as the view
/// direction, its +Y as up, field of view, near, far); without one, a camera that frames the
/// geometry's bounds from the front, raised by 20°, with a 40° field of view.
pub fn frame_camera(frame: &scene::Frame) -> Camera {
    if let Some(c) = &frame.camera {
        let row = |i: usize| DVec3::new(c.view.x_axis[i], c.view.y_axis[i], c.view.z_axis[i]);
        let forward = -row(2);
        let up = row(1);
        let target =
            c.target.filter(|t| (*t - c.eye).length_squared() > 0.0).unwrap_or(c.eye + forward);
        let cam = Camera { position: c.eye, target, up, fov_y: c.fov_y, near: c.near, far: c.far };
        if cam.validate().is_ok() {
            return cam;
        }
    }
    let mut bounds = Aabb::EMPTY;
    for o in &frame.objects {
        if let Some(m) = &o.geometry {
            let t = DAffine3::from_mat4(o.world);
            for p in &m.positions {
                bounds = bounds.grow(t.transform_point3(*p));
            }
        }
    }
    if bounds.is_empty() {
        bounds = Aabb { min: DVec3::splat(-1.0), max: DVec3::splat(1.0) };
    }
    Camera::turntable(&bounds, 0, 1, 40f64.to_radians(), 20f64.to_radians())
}

/// The draw list, camera and settings of a frame (see [`render_frame`]).
pub fn frame_draw_list<'a>(
    frame: &'a scene::Frame,
    style: &FrameStyle,
) -> (DrawList<'a>, Camera, RenderSettings) {
    let mut list = DrawList::new();
    for (i, o) in frame.objects.iter().enumerate() {
        if let Some(mesh) = &o.geometry {
            let mut material = Material::DEFAULT.with_color(PALETTE[i % PALETTE.len()]);
            material.shading = style.shading;
            material.wireframe = style.wireframe;
            list.mesh(mesh, DAffine3::from_mat4(o.world), material);
        }
    }
    let (w, h) = style.size.unwrap_or(frame.image_size);
    let b = frame.background;
    let background = [
        linear_to_srgb(b[0].clamp(0.0, 1.0) as f32),
        linear_to_srgb(b[1].clamp(0.0, 1.0) as f32),
        linear_to_srgb(b[2].clamp(0.0, 1.0) as f32),
        b[3].clamp(0.0, 1.0) as f32,
    ];
    let settings = RenderSettings::DEFAULT
        .with_size(w, h)
        .with_supersample(style.supersample)
        .with_background(background)
        .with_lights(style.lights);
    (list, frame_camera(frame), settings)
}

/// Renders an evaluated scene frame (objects coloured by [`PALETTE`], the scene's background
/// decoded from linear to sRGB).
pub fn render_frame(
    renderer: &mut Renderer,
    frame: &scene::Frame,
    style: &FrameStyle,
) -> Result<Raster, RenderError> {
    let (list, camera, settings) = frame_draw_list(frame, style);
    renderer.render(&list, &camera, &settings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::{DMat4, Mesh};
    use std::sync::Arc;

    fn frame_with(camera: Option<scene::CameraView>) -> scene::Frame {
        let cube = Arc::new(Mesh::unit_cube());
        let world = DMat4::from_translation(DVec3::new(0.5, 0.0, 0.0));
        scene::Frame {
            frame: 1.0,
            time: 0.0,
            fps: 24.0,
            image_size: (40, 30),
            background: [0.0, 0.0, 0.0, 1.0],
            values: vec![],
            objects: vec![
                scene::ObjectPose { local: world, world, geometry: Some(cube) },
                scene::ObjectPose {
                    local: DMat4::IDENTITY,
                    world: DMat4::IDENTITY,
                    geometry: None,
                },
            ],
            camera,
            outputs: vec![],
        }
    }

    #[test]
    fn frame_camera_follows_the_view_matrix() {
        let eye = DVec3::new(0.0, 0.0, 5.0);
        let view = DMat4::look_at_rh(eye, DVec3::ZERO, DVec3::Y);
        let cv = scene::CameraView {
            object: scene::ObjectId::from_index(1),
            eye,
            target: None,
            view,
            fov_y: 0.8,
            near: 0.1,
            far: 100.0,
        };
        let f = frame_with(Some(cv));
        let cam = frame_camera(&f);
        assert!((cam.target - (eye + DVec3::NEG_Z)).length() < 1e-12);
        assert!((cam.up - DVec3::Y).length() < 1e-12);
        let (list, _, settings) = frame_draw_list(&f, &FrameStyle::DEFAULT);
        assert_eq!(list.meshes.len(), 1);
        assert_eq!((settings.width, settings.height), (40, 30));
        // The cube at x = 0.5 appears right of the centre.
        let img = render_frame(&mut Renderer::new(), &f, &FrameStyle::DEFAULT).unwrap();
        let lit = |x: u32| img.get(x, 15).unwrap()[3] > 0.5 && img.get(x, 15).unwrap()[0] > 0.1;
        assert!(lit(23) && !lit(5));
    }

    #[test]
    fn frame_without_camera_frames_the_geometry() {
        let f = frame_with(None);
        let cam = frame_camera(&f);
        assert!(cam.validate().is_ok());
        let img = render_frame(&mut Renderer::new(), &f, &FrameStyle::DEFAULT).unwrap();
        // The centre of the image shows the cube.
        assert!(img.get(20, 15).unwrap()[0] > 0.1);
    }
}
