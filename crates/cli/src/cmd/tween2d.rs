//! `inbetween tween2d keys.json --frames 24 -o out/`: 2D key-frame in-betweening (§4.1) with
//! moving point constraints; SVG and PNG frames, an onion-skin sheet, GIF and APNG.

use std::path::{Path, PathBuf};

use clap::Args;
use tween2d::{DrawOptions, Keys, SvgSource, Tween};

use crate::frames::{frame_file, parse_frame_list};
use crate::{Ctx, Failure};

/// `inbetween tween2d ...`
#[derive(Args, Debug)]
#[command(after_help = "\
Input: a keys file (JSON: keys → curves → points or Bezier control points, correspondence pins,
moving point constraints; see docs/tween2d.md), one SVG with one Inkscape layer per key, or
several SVG files, one per key (at frames 1, 1 + --key-spacing, …).

Outputs in the folder: frame_0001.svg, frame_0001.png, … per frame, onion_skin.png (keys dark,
in-betweens faint), animation.gif and animation.apng.png.

Examples:
  inbetween tween2d --example egg-splat -o out/
  inbetween tween2d keys.json --frames 24 -o out/
  inbetween tween2d keys.json --frames 1-48x2 --format png,gif --scale 2 -o out/
  inbetween tween2d key1.svg key2.svg key3.svg --key-spacing 8 -o out/
  inbetween tween2d layers.svg --format svg -o out/")]
pub(crate) struct Tween2dArgs {
    /// Keys file (.json), a layered .svg, or one .svg per key.
    #[arg(value_name = "KEYS", required_unless_present = "example")]
    inputs: Vec<PathBuf>,
    /// A built-in example instead of a file: egg-splat.
    #[arg(long, value_name = "NAME", conflicts_with = "inputs")]
    example: Option<String>,
    /// N (a count: N frames evenly from the first key to the last, files numbered 1…N) or a
    /// frame list (1-24, 1-48x2, 5,10,12-14: those key-time frames). Default: every whole
    /// frame from the first key to the last.
    #[arg(long, value_name = "N|LIST")]
    frames: Option<String>,
    /// Output folder.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Outputs, comma-separated: svg, png, sheet (onion skin), gif, apng.
    #[arg(long, value_name = "LIST", default_value = "svg,png,sheet,gif,apng")]
    format: String,
    /// Pixels per canvas unit of the PNG, GIF and APNG outputs.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    scale: f64,
    /// Frames per second of GIF and APNG (default: the keys file's fps, 24).
    #[arg(long, value_name = "FPS")]
    fps: Option<f64>,
    /// Frames between keys given as separate SVG files or unlabelled layers.
    #[arg(long, value_name = "N", default_value_t = tween2d::svg::DEFAULT_KEY_SPACING)]
    key_spacing: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Out {
    Svg,
    Png,
    Sheet,
    Gif,
    Apng,
}

fn parse_formats(spec: &str) -> Result<Vec<Out>, Failure> {
    let mut out = Vec::new();
    for item in spec.split(',').map(str::trim) {
        out.push(match item {
            "svg" => Out::Svg,
            "png" => Out::Png,
            "sheet" | "onion" => Out::Sheet,
            "gif" => Out::Gif,
            "apng" => Out::Apng,
            _ => {
                return Err(Failure::input(format!(
                    "--format {spec:?}: {item:?} is not one of svg, png, sheet, gif, apng"
                )));
            }
        });
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Reads SVG files named in a keys file relative to the keys file's folder.
struct FsSvg {
    base: PathBuf,
}

impl SvgSource for FsSvg {
    fn read_svg(&self, name: &str) -> Result<String, String> {
        let p = self.base.join(name);
        std::fs::read_to_string(&p).map_err(|e| format!("{}: cannot read: {e}", p.display()))
    }
}

fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path)
        .map_err(|e| Failure::input(format!("{}: cannot read: {e}", path.display())))
}

fn is_svg(p: &Path) -> bool {
    p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// The keys and the name to use in messages.
fn load(args: &Tween2dArgs) -> Result<(Keys, String), Failure> {
    if let Some(name) = &args.example {
        let keys = tween2d::examples::by_name(name).ok_or_else(|| {
            Failure::input(format!(
                "--example {name:?}: no such example (there is: {})",
                tween2d::examples::NAMES.join(", ")
            ))
        })?;
        return Ok((keys, format!("example {name}")));
    }
    if !(args.key_spacing > 0.0 && args.key_spacing.is_finite()) {
        return Err(Failure::input(format!(
            "--key-spacing {}: must be positive",
            args.key_spacing
        )));
    }
    match args.inputs.as_slice() {
        [one] if !is_svg(one) => {
            let text = read(one)?;
            let base = one.parent().map(Path::to_path_buf).unwrap_or_default();
            let keys = Keys::from_json(&text, &FsSvg { base })
                .map_err(|e| Failure::input(format!("{}: {e}", one.display())))?;
            Ok((keys, one.display().to_string()))
        }
        [one] => {
            let text = read(one)?;
            let doc = tween2d::svg::parse_layers(&text, args.key_spacing)
                .map_err(|e| Failure::input(format!("{}: {e}", one.display())))?;
            let mut keys = Keys::new(doc.keys);
            keys.canvas.width = doc.width;
            keys.canvas.height = doc.height;
            Ok((keys, one.display().to_string()))
        }
        many => {
            if let Some(p) = many.iter().find(|p| !is_svg(p)) {
                return Err(Failure::input(format!(
                    "{}: with several inputs every input must be an SVG key (one per key)",
                    p.display()
                )));
            }
            let mut frames = Vec::new();
            let mut size = None;
            for (i, p) in many.iter().enumerate() {
                let d = tween2d::svg::parse_single(&read(p)?)
                    .map_err(|e| Failure::input(format!("{}: {e}", p.display())))?;
                size.get_or_insert((d.width, d.height));
                frames.push(tween2d::KeyFrame {
                    frame: 1.0 + args.key_spacing * i as f64,
                    curves: d.curves,
                });
            }
            let mut keys = Keys::new(frames);
            if let Some((w, h)) = size {
                keys.canvas.width = w;
                keys.canvas.height = h;
            }
            let names: Vec<String> = many.iter().map(|p| p.display().to_string()).collect();
            Ok((keys, names.join(", ")))
        }
    }
}

/// (output frame, file number) pairs.
fn frame_plan(spec: Option<&str>, tween: &Tween) -> Result<Vec<(f64, i64)>, Failure> {
    let (a, b) = tween.frame_range();
    match spec {
        Some(s) if !s.is_empty() && s.bytes().all(|c| c.is_ascii_digit()) => {
            let n: usize = s
                .parse()
                .map_err(|_| Failure::input(format!("--frames {s:?}: not a frame count")))?;
            if !(1..=100_000).contains(&n) {
                return Err(Failure::input(format!("--frames {n}: give 1 to 100000 frames")));
            }
            Ok(tween.even_frames(n).into_iter().zip(1..).collect())
        }
        Some(s) => {
            let list = parse_frame_list("--frames", s)?;
            if list.len() > 100_000 {
                return Err(Failure::input(format!("--frames {s:?}: more than 100000 frames")));
            }
            Ok(list.into_iter().map(|f| (f as f64, f)).collect())
        }
        None => {
            let (first, last) = (a.ceil() as i64, b.floor() as i64);
            if first > last {
                return Ok(vec![(a, 1)]);
            }
            if last - first >= 100_000 {
                return Err(Failure::input(format!(
                    "the keys span frames {a} to {b}: give --frames N (at most 100000 frames)"
                )));
            }
            Ok((first..=last).map(|f| (f as f64, f)).collect())
        }
    }
}

pub(crate) fn run(args: Tween2dArgs, ctx: &Ctx) -> Result<(), Failure> {
    // --- everything that can be wrong with the request, before any output ------------------
    let formats = parse_formats(&args.format)?;
    if !(args.scale > 0.0 && args.scale.is_finite()) {
        return Err(Failure::input(format!("--scale {}: must be positive", args.scale)));
    }
    if let Some(f) = args.fps
        && !(f > 0.0 && f.is_finite())
    {
        return Err(Failure::input(format!("--fps {f}: must be positive")));
    }
    let (keys, name) = load(&args)?;
    let tween = Tween::new(&keys).map_err(|e| Failure::input(format!("{name}: {e}")))?;
    let plan = frame_plan(args.frames.as_deref(), &tween)?;
    let opts = DrawOptions::DEFAULT.with_scale(args.scale);
    let c = tween.canvas();
    let (w, h) = ((c.width * args.scale).round(), (c.height * args.scale).round());
    if !(1.0..=16384.0).contains(&w) || !(1.0..=16384.0).contains(&h) {
        return Err(Failure::input(format!(
            "{name}: the canvas at --scale {} is {w} × {h} pixels; 1 to 16384 per side",
            args.scale
        )));
    }
    std::fs::create_dir_all(&args.output).map_err(|e| {
        Failure::input(format!("{}: cannot create the output folder: {e}", args.output.display()))
    })?;

    // --- in-between and write ----------------------------------------------------------------
    let times: Vec<f64> = plan.iter().map(|p| p.0).collect();
    let frames = tween.eval_many(&times);
    let needs_images = formats.iter().any(|f| matches!(f, Out::Png | Out::Gif | Out::Apng));
    let images = if needs_images {
        use rayon::prelude::*;
        frames
            .par_iter()
            .map(|f| tween2d::draw_frame(&tween, f, &opts))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Failure::internal(e.to_string()))?
    } else {
        Vec::new()
    };
    let mut written = 0usize;
    for (i, (f, (_, number))) in frames.iter().zip(&plan).enumerate() {
        if formats.contains(&Out::Svg) {
            let p = frame_file(&args.output, *number, "svg");
            inbetween_io::write_atomic_bytes(&p, tween2d::frame_svg(&tween, f).as_bytes())?;
            written += 1;
        }
        if formats.contains(&Out::Png) {
            let p = frame_file(&args.output, *number, "png");
            inbetween_io::image::write(&p, &images[i])?;
            written += 1;
        }
        ctx.debug(format!("frame {} (key time {})", f.frame, f.time));
    }
    let fps = args.fps.unwrap_or(tween.fps());
    let export_err = |e: export::ExportError| Failure::input(e.to_string());
    if formats.contains(&Out::Sheet) {
        let sheet = tween2d::onion_skin(&tween, &frames, &opts)
            .map_err(|e| Failure::internal(e.to_string()))?;
        inbetween_io::image::write(&args.output.join("onion_skin.png"), &sheet)?;
        written += 1;
    }
    if formats.contains(&Out::Gif) {
        export::save_gif(&args.output.join("animation.gif"), &images, fps).map_err(export_err)?;
        written += 1;
    }
    if formats.contains(&Out::Apng) {
        export::save_apng(&args.output.join("animation.apng.png"), &images, fps)
            .map_err(export_err)?;
        written += 1;
    }
    ctx.info(format!(
        "{name}: {} frames ({} keys, {} curves) → {} files in {}",
        frames.len(),
        tween.key_times().len(),
        tween.tracks().len(),
        written,
        args.output.display()
    ));
    Ok(())
}
