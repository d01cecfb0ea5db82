//! Scene-graph node types of inbetween: the algorithm crates as dataflow nodes of the scene
//! language (Parent §4.2.4).
//!
//! [`registry`] is [`NodeRegistry::with_builtins`] plus:
//!
//! | type | what | crate |
//! |---|---|---|
//! | `lattice` | FFD lattice (Bernstein or local cubic bases), control points moved by inputs, an animated tool offset; a second output `cage` (the posed control points and their edges, carried in the frame for editors) | `deform` |
//! | `simple_deform` | Blender's twist, bend, taper, stretch with angle/factor inputs | `deform` |
//! | `barr` | Barr's taper, twist, bend and Maya-style flare, squash, sine, wave | `deform` |
//! | `pull` | pick a vertex and pull it with a falloff over a metric | `deform` |
//! | `blend` | blend shapes: targets, in-betweens, correctives, one weight input per target | `blend` |
//! | `shape_interp` | 3D shape interpolation A → B at `t` (matching, star, resample, sphere) | `shape` |
//! | `image_morph` | Beier–Neely morph of two images along line pairs at `t` | `morph` |
//! | `picture` | a procedural image (disc, square, star, ring) for image nodes | — |
//!
//! Every mesh node takes its mesh as the first input and gives one mesh output, so nodes
//! chain: `node b = blend(head, …)` then `node t = simple_deform(b, "twist", angle: …)`.
//! Load-time choices (a mode, a basis, a resolution, target names) are string arguments;
//! everything numeric is an input, so keys, expressions and actors drive it.
//!
//! # Bind once
//! Work that depends only on the input geometry — a lattice binding, pull weights, a
//! blend-shape rig's sparse deltas, sphere maps and the merged topology — is computed the
//! first time and kept while the node receives the *same* input meshes (compared by `Arc`
//! identity, which the evaluator preserves for time-independent upstream nodes: it computes
//! them once). A node whose input mesh changes every frame (downstream of an animated
//! deformer) rebinds every frame, which is then what the data asks for.
//!
//! # Errors
//! Factories check their string arguments when the scene loads (an unknown mode, a bad
//! resolution, a target file with another connectivity: a load error on the `node` line);
//! evaluation errors (non-finite inputs, incompatible meshes) name the input and the problem.
//!
//! ```
//! let text = "node s = icosphere(radius: 1, detail: 1)\n\
//!             node t = simple_deform(s, \"twist\", angle: 10 * frame)\n\
//!             object o { geometry t }\n";
//! let loaded = script::load_with("t.inb", text, &scene::NoAssets, &inbetween_nodes::registry()).unwrap();
//! let mut ev = scene::Evaluator::new(loaded.scene);
//! let frame = ev.evaluate(3.0).unwrap();
//! assert_eq!(frame.objects[0].geometry.as_ref().unwrap().vertex_count(), 42);
//! ```

mod blendshape;
mod cache;
mod deformers;
mod image;
mod ports;
mod shape_interp;

use scene::NodeRegistry;

pub use blendshape::BlendNode;
pub use deformers::{BarrNode, LatticeNode, PullNode, SimpleDeformNode};
pub use image::{ImageMorphNode, PictureNode};
pub use shape_interp::ShapeInterpNode;

/// The built-in node types plus the deformer, blend-shape, shape-interpolation and
/// image-morph nodes (see the crate docs; [`NodeRegistry::types`] lists each with its doc).
pub fn registry() -> NodeRegistry {
    let mut r = NodeRegistry::with_builtins();
    r.register("lattice", LatticeNode::DOC, |args, _| Ok(Box::new(LatticeNode::from_args(args)?)));
    r.register("simple_deform", SimpleDeformNode::DOC, |args, _| {
        Ok(Box::new(SimpleDeformNode::from_args(args)?))
    });
    r.register("barr", BarrNode::DOC, |args, _| Ok(Box::new(BarrNode::from_args(args)?)));
    r.register("pull", PullNode::DOC, |args, _| Ok(Box::new(PullNode::from_args(args)?)));
    r.register("blend", BlendNode::DOC, |args, loader| {
        Ok(Box::new(BlendNode::from_args(args, loader)?))
    });
    r.register("shape_interp", ShapeInterpNode::DOC, |args, _| {
        Ok(Box::new(ShapeInterpNode::from_args(args)?))
    });
    r.register("image_morph", ImageMorphNode::DOC, |args, loader| {
        Ok(Box::new(ImageMorphNode::from_args(args, loader)?))
    });
    r.register("picture", PictureNode::DOC, |args, _| Ok(Box::new(PictureNode::from_args(args)?)));
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::Mesh;
    use scene::{Evaluator, Value};

    const ALL_NODES: &str = include_str!("../tests/data/all_nodes.inb");

    fn load(text: &str) -> Result<script::Loaded, script::LoadFailure> {
        script::load_with("all_nodes.inb", text, &scene::NoAssets, &registry())
    }

    #[test]
    fn a_scene_using_every_node_loads_and_evaluates() {
        let loaded = load(ALL_NODES).unwrap_or_else(|f| panic!("{}", f.render()));
        let face = loaded.scene.channel("face.smile").unwrap();
        let mut ev = Evaluator::new(loaded.scene);
        let head = Mesh::icosphere(1.0, 2);
        // Frame 1: weights 0, twist 0, taper 1, lattice at rest: the head (lattice rounding).
        let f1 = ev.evaluate(1.0).unwrap();
        assert_eq!(f1.value(face), 0.0);
        let g = f1.objects[0].geometry.as_ref().unwrap();
        assert_eq!(g.vertex_count(), head.vertex_count());
        for (a, b) in g.positions.iter().zip(&head.positions) {
            assert!((*a - *b).length() < 1e-14, "{a} vs {b}");
        }
        // The shape interpolation starts at the cube (merged topology, cube's volume).
        let m = f1.objects[1].geometry.as_ref().unwrap();
        assert!((m.signed_volume() - 1.5f64.powi(3)).abs() < 1e-12);
        let img = match &f1.outputs[0] {
            (name, Value::Image(i)) if name == "image" => i.clone(),
            other => panic!("{other:?}"),
        };
        assert_eq!((img.width(), img.height()), (32, 24));
        // Frame 10: everything moved; the morph ends on the star.
        let f10 = ev.evaluate(10.0).unwrap();
        let g10 = f10.objects[0].geometry.as_ref().unwrap();
        assert!(g10.positions.iter().zip(&head.positions).any(|(a, b)| (*a - *b).length() > 0.05));
        let m10 = f10.objects[1].geometry.as_ref().unwrap();
        let ball = Mesh::icosphere(1.0, 1);
        assert!((m10.signed_volume() - ball.signed_volume()).abs() < 1e-12);
        assert_eq!(m10.raw_faces(), m.raw_faces());
        // The node graph computed the time-independent nodes (primitives, targets, pictures)
        // once: 8 of them, plus the 6 time-dependent nodes in each of the two frames.
        let evals = ev.stats.node_evals.load(std::sync::atomic::Ordering::Relaxed);
        assert_eq!(evals, 8 + 6 * 2, "{evals}");
    }

    #[test]
    fn blend_after_a_deformer_blends_the_deformed_shapes() {
        // Base and target both twisted by an animated angle, then blended: at weight 1 the
        // result is the twisted target; the rig rebinds as its inputs change every frame.
        let text = "node s = icosphere(radius: 1, detail: 2)\n\
                    node up = pull(s, seed: (0, 1, 0), radius: 0.8, move: (0.3, 0.4, 0))\n\
                    node ts = simple_deform(s, \"twist\", angle: 20 * frame)\n\
                    node tu = simple_deform(up, \"twist\", angle: 20 * frame)\n\
                    node b = blend(ts, \"up\", up_shape: tu, up: 1)\n\
                    output b as \"blended\"\noutput tu as \"target\"\n";
        let loaded = load(text).unwrap_or_else(|f| panic!("{}", f.render()));
        let mut ev = Evaluator::new(loaded.scene);
        for f in [2.0, 5.0] {
            let frame = ev.evaluate(f).unwrap();
            let mesh = |name: &str| {
                frame.outputs.iter().find(|o| o.0 == name).and_then(|o| o.1.as_mesh().cloned())
            };
            let (b, t) = (mesh("blended").unwrap(), mesh("target").unwrap());
            for (p, q) in b.positions.iter().zip(&t.positions) {
                assert!((*p - *q).length() < 1e-12, "frame {f}: {p} vs {q}");
            }
        }
    }

    /// An object whose geometry comes through a lattice carries the lattice's cage in its
    /// frames (`OBJECT.NODE`), moving with the animated control point and the tool, also when
    /// another deformer follows the lattice.
    #[test]
    fn the_cage_of_a_lattice_is_carried_in_the_frame() {
        let text = "node s = icosphere(radius: 1, detail: 1)\n\
                    node lat = lattice(s, \"bernstein\", \"2x2x2\", min: (-1, -1, -1), max: (1, 1, 1), \
                    tool: (frame - 1, 0, 0), p_1_1_1: (0, frame / 10, 0))\n\
                    node tw = simple_deform(lat, \"twist\", angle: 10)\n\
                    object o { geometry tw }\nobject plain { geometry s }\n";
        let loaded = load(text).unwrap_or_else(|f| panic!("{}", f.render()));
        let mut ev = Evaluator::new(loaded.scene);
        for f in [1.0, 5.0] {
            let frame = ev.evaluate(f).unwrap();
            let cages: Vec<_> = frame
                .outputs
                .iter()
                .filter_map(
                    |(n, v)| if let Value::Lines(l) = v { Some((n.as_str(), l)) } else { None },
                )
                .collect();
            assert_eq!(
                cages.len(),
                1,
                "only the lattice's object: {:?}",
                cages.iter().map(|c| c.0).collect::<Vec<_>>()
            );
            let (name, cage) = cages[0];
            assert_eq!(name, "o.lat");
            assert_eq!((cage.points.len(), cage.edges.len()), (8, 12));
            // Point (1, 1, 1): the box corner moved by the tool, plus the animated offset.
            let want = geom::DVec3::new(1.0 + (f - 1.0), 1.0 + f / 10.0, 1.0);
            assert!((cage.points[7] - want).length() < 1e-14, "frame {f}: {}", cage.points[7]);
            assert!(
                (cage.points[0] - geom::DVec3::new(-1.0 + (f - 1.0), -1.0, -1.0)).length() < 1e-14
            );
        }
    }

    #[test]
    fn bad_node_arguments_are_load_errors_on_the_node_line() {
        let text =
            "node s = icosphere()\nnode t = simple_deform(s, \"twirl\")\nobject o { geometry t }\n";
        let f = load(text).unwrap_err();
        let r = f.render();
        assert!(r.contains("twirl") && r.contains(":2:"), "{r}");
        let text = "node s = icosphere()\nnode b = blend(s, \"smile\", smile_shape: s, frown: 1)\n";
        let r = load(text).unwrap_err().render();
        assert!(r.contains("no input `frown`"), "{r}");
    }

    #[test]
    fn every_type_has_a_one_line_doc() {
        let r = registry();
        let names: Vec<&str> = r.types().map(|t| t.0).collect();
        for t in [
            "lattice",
            "simple_deform",
            "barr",
            "pull",
            "blend",
            "shape_interp",
            "image_morph",
            "picture",
            "cube",
            "transform",
        ] {
            assert!(names.contains(&t), "{t} missing from {names:?}");
        }
        for (name, doc) in r.types() {
            assert!(!doc.is_empty() && !doc.contains('\n'), "{name}: {doc:?}");
            assert!(doc.starts_with(name), "{name}: the doc starts with the call form: {doc}");
        }
    }
}
