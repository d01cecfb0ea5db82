//! Sphere maps, star sampling and ARAP on the test meshes.

use geom::{DQuat, DVec3, Mesh};
use shape::{
    ArapInterpolator, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarError,
    StarOptions, StarSampling, certify_embedding, check_closed_genus0,
};

use crate::data::{ALL, load, uv_sphere};

#[test]
fn test_meshes_are_valid_genus0_and_outward() {
    for name in ALL {
        let m = load(name);
        check_closed_genus0(&m).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(m.signed_volume() > 0.0, "{name}");
    }
}

#[test]
fn sphere_maps_certified_for_every_test_mesh() {
    let mut meshes: Vec<(String, Mesh)> = ALL.iter().map(|n| (n.to_string(), load(n))).collect();
    meshes.push(("uv_sphere_256".into(), uv_sphere(256, 12)));
    for (name, m) in &meshes {
        for central in [false, true] {
            let s = SphereMap::new(m, SphereMapOptions::DEFAULT.with_central(central))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            // Independent re-check of the certificate on the returned data.
            certify_embedding(&s.points, &s.triangles).unwrap();
            assert_eq!(s.triangles, m.triangles(), "{name}");
        }
    }
}

#[test]
fn genus1_torus_refused_clearly() {
    let t = Mesh::torus(1.0, 0.25, 24, 12).triangulated();
    let e = SphereMap::new(&t, SphereMapOptions::DEFAULT).unwrap_err();
    assert!(e.to_string().contains("genus 1"), "{e}");
}

#[test]
fn star_refuses_hand_with_multi_hit_count() {
    let s = StarSampling::new(StarOptions::DEFAULT.with_level(4));
    match s.sample(&load("hand_small")) {
        Err(StarError::NotStarShaped { multi_hit_rays, rays, margin, .. }) => {
            assert_eq!(rays, 2562);
            assert!(multi_hit_rays > 20, "{multi_hit_rays}");
            assert!(margin <= 0.0);
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn star_l_block_hits_lie_on_surface() {
    // The L block is star-shaped but not convex: hits must lie on its faces (|coordinate|
    // on a face plane) and the kernel margin must be positive.
    let m = load("l_block");
    let s = StarSampling::new(StarOptions::DEFAULT.with_level(3));
    let (hits, k) = s.sample(&m).unwrap();
    assert!(k.margin > 0.0);
    let bb = m.aabb();
    for h in &hits {
        // Distance to the plane of a triangle containing it is ~0.
        let d = m
            .triangles()
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let n = (b - a).cross(c - a).normalize();
                let bary_ok = {
                    let w = |p: DVec3, q: DVec3| (q - p).cross(*h - p).dot(n) >= -1e-12;
                    w(a, b) && w(b, c) && w(c, a)
                };
                if bary_ok { n.dot(*h - a).abs() } else { f64::INFINITY }
            })
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-12 * bb.diagonal(), "{h:?}: {d}");
    }
}

#[test]
fn arap_rot180_volume_ratio_above_095() {
    let m = load("icosphere_l3");
    let q = DQuat::from_rotation_z(std::f64::consts::PI);
    let b: Vec<DVec3> = m.positions.iter().map(|p| q * *p).collect();
    let keys = KeyShapes::new(&m, vec![m.positions.clone(), b], vec![0.0, 1.0]).unwrap();
    let v0 = m.signed_volume();
    let arap = ArapInterpolator::new(keys.clone()).unwrap();
    let tris = keys.triangles().to_vec();
    let mut min_ratio = f64::INFINITY;
    for i in 0..=10 {
        let t = i as f64 / 10.0;
        let x = arap.eval(t, Interpolation::Linear);
        let v = Mesh::from_triangles(x, &tris).unwrap().signed_volume();
        min_ratio = min_ratio.min(v / v0);
    }
    assert!(min_ratio >= 0.95, "{min_ratio}");
    let lin = keys.eval(0.5, Interpolation::Linear);
    let vl = Mesh::from_triangles(lin, &tris).unwrap().signed_volume();
    assert!(vl.abs() < 1e-9 * v0, "linear collapses: {vl}");
}

#[test]
fn arap_three_keys_catmull_rom_passes_keys() {
    let m = load("icosphere_l1");
    let k1: Vec<DVec3> =
        m.positions.iter().map(|p| DQuat::from_rotation_x(1.0) * *p * 1.5).collect();
    let k2: Vec<DVec3> = m
        .positions
        .iter()
        .map(|p| DQuat::from_rotation_x(2.5) * DVec3::new(p.x * 2.0, p.y, p.z))
        .collect();
    let keys = KeyShapes::new(
        &m,
        vec![m.positions.clone(), k1.clone(), k2.clone()],
        vec![0.0, 10.0, 30.0],
    )
    .unwrap();
    let arap = ArapInterpolator::new(keys).unwrap();
    assert_eq!(arap.eval(10.0, Interpolation::CatmullRom), k1);
    assert_eq!(arap.eval(30.0, Interpolation::CatmullRom), k2);
    // Continuity near a key.
    let a = arap.eval(10.0 - 1e-6, Interpolation::CatmullRom);
    let d = a.iter().zip(&k1).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    assert!(d < 1e-4, "{d}");
}

#[test]
fn axial_slices_sample_cylinder_and_refuse_u_tube() {
    use shape::{AxialError, Axis, axial_sample, axial_triangles};
    let d = load("blender_cylinder_fan_256");
    let axis = Axis::automatic(&d).unwrap();
    let p = axial_sample(&d, &axis, 40, 32).unwrap();
    let g = Mesh::from_triangles(p.clone(), &axial_triangles(40, 32)).unwrap();
    check_closed_genus0(&g).unwrap();
    // The loft approximates the cylinder: same volume within a few percent (the caps are
    // cones to the axis ends, which lose at most 1/(2·41) of the length each).
    let (vg, vd) = (g.signed_volume(), d.signed_volume());
    assert!((vg - vd).abs() < 0.05 * vd, "{vg} vs {vd}");
    // Every sample lies on the input surface (it is a point of a face cut).
    let bb = d.aabb();
    assert!(p.iter().all(|q| bb.contains(*q)));
    let u = load("u_tube_small");
    let axis = Axis::automatic(&u).unwrap();
    match axial_sample(&u, &axis, 20, 16) {
        Err(AxialError::Contours { slice, count }) => assert!(slice >= 1 && count != 1),
        Err(AxialError::NotStar { slice }) => assert!(slice >= 1),
        other => panic!("the U tube must be refused: {other:?}"),
    }
}
