//! `inbetween blend BASE --target NAME=FILE ... --weights weights.json -o out/`: blend shapes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use blend::{BlendShapes, Combination, Inbetween, SparseDelta, Target};
use clap::Args;
use curves::{Channel, ChannelOptions, Key};
use geom::Mesh;
use serde_json::Value;

use crate::frames::{frame_file, parse_frame_list};
use crate::{Ctx, Failure};

/// `inbetween blend ...`
#[derive(Args, Debug)]
#[command(after_help = "\
Targets share the base's connectivity (same vertex count and faces). A base in .glb/.gltf
with morph targets brings its targets along (named by mesh.extras.targetNames).

The weights file:
  {\"frames\": \"1-48\",                      (optional; --frames overrides)
   \"fps\": 24,                              (for the .glb; default 24)
   \"inbetween\": \"linear\" | \"catmull_rom\", (how in-between shapes are joined)
   \"weights\": {\"smile\": 0.5,                              a constant
               \"blink\": [[1, 0], [12, 1], [24, 0]],        linear keys [frame, weight]
               \"jaw\": {\"keys\": [{\"t\": 1, \"v\": 0}, …]}},  a curve, as `curve eval` reads
   \"masks\": {\"smile\": [1, 1, 0.5, …]}}    (one value per vertex, optional)

Examples:
  inbetween blend head.obj --target smile=smile.obj --target blink=blink.obj \\
      --weights weights.json -o out/
  inbetween blend head.obj --target open=open.obj --inbetween open@0.5=half_open.obj \\
      --corrective fix=fix.obj:smile*open --weights w.json -o out/ --format obj,glb")]
pub(crate) struct BlendArgs {
    /// The base mesh: .obj, .ply, .stl, .gltf or .glb.
    base: PathBuf,
    /// A target `NAME=FILE` (repeat for more).
    #[arg(long = "target", value_name = "NAME=FILE")]
    targets: Vec<String>,
    /// An in-between shape `NAME@WEIGHT=FILE` of the target NAME (repeat for more).
    #[arg(long = "inbetween", value_name = "NAME@W=FILE")]
    inbetweens: Vec<String>,
    /// A corrective `NAME=FILE:A*B` (product of weights) or `NAME=FILE:min(A,B)`.
    #[arg(long = "corrective", value_name = "NAME=FILE:A*B")]
    correctives: Vec<String>,
    /// The weights file (JSON; see below).
    #[arg(long, value_name = "weights.json")]
    weights: PathBuf,
    /// The output directory: frame_####.obj per frame, and blend.glb with --format glb.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Frames, e.g. `1-48` or `1-100,120,200-240x10` (default: the weights file's).
    #[arg(long, value_name = "LIST")]
    frames: Option<String>,
    /// Output formats: obj, ply, glb (comma-separated).
    #[arg(long, default_value = "obj", value_name = "LIST")]
    format: String,
}

enum Weight {
    Const(f64),
    Curve(Box<Channel>),
}

impl Weight {
    fn at(&self, frame: f64) -> f64 {
        match self {
            Weight::Const(v) => *v,
            Weight::Curve(c) => c.eval(frame),
        }
    }
}

struct WeightsFile {
    frames: Option<String>,
    fps: f64,
    inbetween: Inbetween,
    weights: BTreeMap<String, Weight>,
    masks: BTreeMap<String, Vec<f64>>,
}

fn read_weights(path: &Path) -> Result<WeightsFile, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::from(inbetween_io::Error::from_io(path, &e)))?;
    let bad =
        |field: &str, msg: String| Failure::input(format!("{}: {field}: {msg}", path.display()));
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        Failure::input(format!("{}:{}:{}: invalid JSON: {e}", path.display(), e.line(), e.column()))
    })?;
    let o = v.as_object().ok_or_else(|| bad("(top level)", "expected an object".into()))?;
    for k in o.keys() {
        if !["frames", "fps", "inbetween", "weights", "masks"].contains(&k.as_str()) {
            return Err(bad(
                k,
                "unknown field (expected frames, fps, inbetween, weights, masks)".into(),
            ));
        }
    }
    let frames = match o.get("frames") {
        None => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(Value::Array(a)) if a.len() == 2 && a.iter().all(|x| x.as_i64().is_some()) => {
            Some(format!("{}-{}", a[0].as_i64().unwrap_or(0), a[1].as_i64().unwrap_or(0)))
        }
        Some(_) => return Err(bad("frames", "expected \"A-B\" or [A, B]".into())),
    };
    let fps = match o.get("fps") {
        None => 24.0,
        Some(x) => match x.as_f64() {
            Some(f) if f > 0.0 && f.is_finite() => f,
            _ => return Err(bad("fps", "expected a positive number".into())),
        },
    };
    let inbetween = match o.get("inbetween").map(|x| x.as_str()) {
        None | Some(Some("linear")) => Inbetween::Linear,
        Some(Some("catmull_rom")) => Inbetween::CatmullRom,
        _ => return Err(bad("inbetween", "expected \"linear\" or \"catmull_rom\"".into())),
    };
    let mut weights = BTreeMap::new();
    let wobj = o
        .get("weights")
        .and_then(Value::as_object)
        .ok_or_else(|| bad("weights", "required: an object {name: weight}".into()))?;
    for (name, w) in wobj {
        let field = format!("weights.{name}");
        let weight = match w {
            Value::Number(n) => Weight::Const(n.as_f64().unwrap_or(f64::NAN)),
            Value::Array(keys) => {
                let mut ks = Vec::with_capacity(keys.len());
                for (i, k) in keys.iter().enumerate() {
                    let pair = k.as_array().filter(|p| p.len() == 2);
                    let (Some(t), Some(v)) =
                        (pair.and_then(|p| p[0].as_f64()), pair.and_then(|p| p[1].as_f64()))
                    else {
                        return Err(bad(
                            &format!("{field}[{i}]"),
                            "expected [frame, weight]".into(),
                        ));
                    };
                    ks.push(Key::linear(t, v));
                }
                let c = Channel::new(ks, ChannelOptions::DEFAULT)
                    .map_err(|e| bad(&field, e.to_string()))?;
                Weight::Curve(Box::new(c))
            }
            Value::Object(_) => {
                let c =
                    curves::format::parse_curve_value(w).map_err(|e| bad(&field, e.to_string()))?;
                Weight::Curve(Box::new(c.channel))
            }
            _ => {
                return Err(bad(
                    &field,
                    "expected a number, [[frame, weight], ...] or a curve".into(),
                ));
            }
        };
        if let Weight::Const(c) = weight
            && !c.is_finite()
        {
            return Err(bad(&field, "not a finite number".into()));
        }
        weights.insert(name.clone(), weight);
    }
    let mut masks = BTreeMap::new();
    if let Some(m) = o.get("masks") {
        let m = m.as_object().ok_or_else(|| bad("masks", "expected an object".into()))?;
        for (name, vals) in m {
            let arr = vals
                .as_array()
                .ok_or_else(|| bad(&format!("masks.{name}"), "expected an array".into()))?;
            let mut out = Vec::with_capacity(arr.len());
            for (i, x) in arr.iter().enumerate() {
                out.push(x.as_f64().filter(|f| f.is_finite()).ok_or_else(|| {
                    bad(&format!("masks.{name}[{i}]"), "expected a finite number".into())
                })?);
            }
            masks.insert(name.clone(), out);
        }
    }
    Ok(WeightsFile { frames, fps, inbetween, weights, masks })
}

fn split_pair<'a>(flag: &str, s: &'a str, sep: char) -> Result<(&'a str, &'a str), Failure> {
    s.split_once(sep)
        .filter(|(a, b)| !a.is_empty() && !b.is_empty())
        .ok_or_else(|| Failure::input(format!("{flag} {s:?}: expected NAME{sep}…")))
}

fn load_target(base: &Mesh, file: &Path) -> Result<SparseDelta, Failure> {
    let m = inbetween_io::read_mesh(file)?;
    SparseDelta::from_meshes(base, &m)
        .map_err(|e| Failure::input(format!("{}: {e}", file.display())))
}

pub(crate) fn run(args: BlendArgs, ctx: &Ctx) -> Result<(), Failure> {
    let formats: Vec<&str> = args.format.split(',').map(str::trim).collect();
    for f in &formats {
        if !["obj", "ply", "glb"].contains(f) {
            return Err(Failure::input(format!(
                "--format: unknown format {f:?} (use obj, ply, glb)"
            )));
        }
    }
    let wf = read_weights(&args.weights)?;
    let ext = args.base.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let (base, mut rig) = if ext == "glb" || ext == "gltf" {
        match inbetween_io::gltf::read_morph_targets(&args.base, &inbetween_io::Limits::DEFAULT) {
            Ok(mt) => {
                let mut rig = BlendShapes::new(mt.base.positions.clone())
                    .map_err(|e| Failure::input(format!("{}: {e}", args.base.display())))?;
                for (name, pos) in mt.names.iter().zip(&mt.targets) {
                    let d =
                        SparseDelta::from_shapes(&mt.base.positions, pos, 0.0).map_err(|e| {
                            Failure::input(format!("{}: target {name}: {e}", args.base.display()))
                        })?;
                    rig.add_target(Target::new(name.clone(), d))
                        .map_err(|e| Failure::input(format!("{}: {e}", args.base.display())))?;
                }
                (mt.base, rig)
            }
            Err(_) => {
                let m = inbetween_io::read_mesh(&args.base)?;
                let rig = BlendShapes::new(m.positions.clone())
                    .map_err(|e| Failure::input(format!("{}: {e}", args.base.display())))?;
                (m, rig)
            }
        }
    } else {
        let m = inbetween_io::read_mesh(&args.base)?;
        let rig = BlendShapes::new(m.positions.clone())
            .map_err(|e| Failure::input(format!("{}: {e}", args.base.display())))?;
        (m, rig)
    };
    // Plain targets, with their in-betweens and masks.
    let mut inbetweens: BTreeMap<String, Vec<(f64, SparseDelta)>> = BTreeMap::new();
    for s in &args.inbetweens {
        let (lhs, file) = split_pair("--inbetween", s, '=')?;
        let (name, w) = split_pair("--inbetween", lhs, '@')?;
        let w: f64 =
            w.parse().ok().filter(|w: &f64| w.is_finite() && *w != 0.0).ok_or_else(|| {
                Failure::input(format!(
                    "--inbetween {s:?}: the weight must be a finite non-zero number"
                ))
            })?;
        inbetweens
            .entry(name.to_string())
            .or_default()
            .push((w, load_target(&base, Path::new(file))?));
    }
    let rig_err = |e: blend::BlendError| Failure::input(format!("{e}"));
    for s in &args.targets {
        let (name, file) = split_pair("--target", s, '=')?;
        let mut t = Target::new(name, load_target(&base, Path::new(file))?);
        if let Some(ib) = inbetweens.remove(name) {
            t = t.with_inbetweens(ib, wf.inbetween);
        }
        if let Some(m) = wf.masks.get(name) {
            t = t.with_mask(m.clone());
        }
        rig.add_target(t).map_err(|e| Failure::input(format!("--target {name}: {e}")))?;
    }
    if let Some(name) = inbetweens.keys().next() {
        return Err(Failure::input(format!("--inbetween {name}@…: no --target named {name:?}")));
    }
    for s in &args.correctives {
        let (name, rest) = split_pair("--corrective", s, '=')?;
        let (file, expr) = rest.rsplit_once(':').ok_or_else(|| {
            Failure::input(format!(
                "--corrective {s:?}: expected NAME=FILE:A*B or NAME=FILE:min(A,B)"
            ))
        })?;
        let (kind, of): (Combination, Vec<String>) =
            if let Some(inner) = expr.strip_prefix("min(").and_then(|e| e.strip_suffix(')')) {
                (Combination::Min, inner.split(',').map(|x| x.trim().to_string()).collect())
            } else {
                (Combination::Product, expr.split('*').map(|x| x.trim().to_string()).collect())
            };
        let mut t =
            Target::new(name, load_target(&base, Path::new(file))?).with_combination(kind, of);
        if let Some(m) = wf.masks.get(name) {
            t = t.with_mask(m.clone());
        }
        rig.add_target(t).map_err(|e| Failure::input(format!("--corrective {name}: {e}")))?;
    }
    if rig.targets().is_empty() {
        return Err(Failure::input(
            "no targets: give --target NAME=FILE (or a .glb base with morph targets)",
        ));
    }
    for name in wf.weights.keys().chain(wf.masks.keys()) {
        if rig.target_index(name).is_none() {
            return Err(Failure::input(format!(
                "{}: weights.{name}: no target is named {name:?}",
                args.weights.display()
            )));
        }
    }
    let frame_spec = args.frames.clone().or(wf.frames.clone()).unwrap_or_else(|| "1".into());
    let frames = parse_frame_list("--frames", &frame_spec)?;
    let per_frame_weights = |f: i64| -> Vec<f64> {
        rig.targets()
            .iter()
            .map(|t| wf.weights.get(&t.name).map_or(0.0, |w| w.at(f as f64)))
            .collect()
    };
    let mut term_weights = Vec::new();
    // Every input is read and checked: only now may the output folder appear.
    if !args.output.is_dir() {
        std::fs::create_dir_all(&args.output).map_err(|e| {
            Failure::input(format!(
                "{}: cannot create the output directory: {e}",
                args.output.display()
            ))
        })?;
    }
    for &f in &frames {
        let w = per_frame_weights(f);
        let out = rig.evaluate(&w).map_err(rig_err)?;
        if formats.contains(&"glb") {
            term_weights.push(rig.term_weights(&w).map_err(rig_err)?);
        }
        let mut mesh = base.clone();
        mesh.positions = out;
        for fmt in &formats {
            if *fmt == "glb" {
                continue;
            }
            let p = frame_file(&args.output, f, fmt);
            inbetween_io::write_mesh(&p, &mesh, true)?;
        }
        ctx.debug(format!("frame {f}"));
    }
    if formats.contains(&"glb") {
        let terms = rig.morph_terms();
        let n = terms.len();
        let mut doc = export::GltfDocument::new(wf.fps, frames[0] as f64);
        doc.meshes.push(export::GltfMesh {
            name: "blend".into(),
            mesh: base.clone(),
            normals: true,
            targets: terms
                .into_iter()
                .map(|(name, positions)| export::MorphTarget { name, positions })
                .collect(),
            weights: vec![0.0; n],
        });
        let mut node = export::GltfNode::new("blend");
        node.mesh = Some(0);
        doc.nodes.push(node);
        doc.roots.push(0);
        doc.tracks.push(export::Track {
            node: 0,
            target: export::TrackTarget::Weights,
            sampler: export::Sampler::linear(
                frames.iter().map(|&f| f as f64).collect(),
                term_weights.concat(),
            ),
        });
        let p = args.output.join("blend.glb");
        doc.save_glb(&p).map_err(|e| Failure::input(format!("{}: {e}", p.display())))?;
    }
    ctx.info(format!(
        "wrote {} frames ({} targets) to {}",
        frames.len(),
        rig.targets().len(),
        args.output.display()
    ));
    Ok(())
}
