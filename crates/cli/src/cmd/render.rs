//! `inbetween render scene.inb`: evaluate a scene and write frames (PNG sequences, OBJ
//! sequences), animations (GIF, APNG, MP4, `WebM`) and scene files (glTF, USDA).
//!
//! Farm conventions: `--frames 1-100,120,200-240x10`, `--shard I/N` (a contiguous share of
//! the selected frames, I from 1 to N as farm managers count), `--no-overwrite` (skip frames
//! whose file exists, to resume), `--placeholders` (claim each frame by creating its file first, so workers sharing a folder
//! never render the same frame). Every file is written as `NAME.part` and renamed; Ctrl-C stops
//! after the current frame, removes its `.part` file and says how far it got (exit 130).
//! Progress: a bar on a terminal, plain `frame N/M` lines otherwise (for farm managers).
//!
//! A 2D scene (image morphs, pictures) is drawn as its image output named `image`
//! (`output NODE as "image"`) instead of a 3D preview.
//!
//! Bad input — an unknown format, an unwritable output folder, frames outside the scene, a
//! whole-sequence format with `--shard` — is reported before any frame is rendered.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

use crate::frames::{frame_file, parse_frame_list};
use crate::loader::FsLoader;
use crate::{Ctx, Failure};

/// `inbetween render ...`
#[derive(Args, Debug)]
pub(crate) struct RenderArgs {
    /// The scene file (.inb).
    pub(crate) scene: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long, default_value = "render")]
    pub(crate) output: PathBuf,
    /// Frames: `N`, `A-B`, `A-BxS`, comma-separated (default: the scene's range).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub(crate) frames: Option<String>,
    /// Render only share I of N (1 ≤ I ≤ N) of the selected frames, split contiguously.
    #[arg(long, value_name = "I/N")]
    pub(crate) shard: Option<String>,
    /// Skip frames whose output file already exists and is not empty.
    #[arg(long)]
    pub(crate) no_overwrite: bool,
    /// Claim each frame by creating its (empty) file before rendering it; frames claimed by
    /// another worker are skipped.
    #[arg(long)]
    pub(crate) placeholders: bool,
    /// Outputs, comma-separated: png, gif, apng, mp4, webm, gltf, obj, usda.
    #[arg(long, value_delimiter = ',', default_value = "png")]
    pub(crate) format: Vec<String>,
    /// Supersampling factor (1 to 8).
    #[arg(long, default_value_t = 2)]
    pub(crate) supersample: u32,
    /// Draw mesh edges over the shading.
    #[arg(long)]
    pub(crate) wireframe: bool,
    /// Image size instead of the scene's (set by `inbetween demo --quick`; not a flag).
    #[arg(skip)]
    pub(crate) size: Option<(u32, u32)>,
}

/// What a render made, for callers that go on with it (`inbetween demo`).
pub(crate) struct Rendered {
    /// The rendered frame numbers, in order.
    pub(crate) frames: Vec<i64>,
    /// The frame images, when an animation format was asked for (else empty).
    pub(crate) images: Vec<geom::Raster>,
}

/// The picture of a frame: the scene's image output named `image` when it has one (2D scenes:
/// image morphs, pictures; `output NODE as "image"`), else the 3D preview of its objects.
fn frame_image(
    renderer: &mut render::Renderer,
    frame: &scene::Frame,
    style: &render::FrameStyle,
) -> Result<geom::Raster, render::RenderError> {
    for (name, value) in &frame.outputs {
        if let (true, scene::Value::Image(img)) = (name == "image", value) {
            return Ok((**img).clone());
        }
    }
    render::render_frame(renderer, frame, style)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Format {
    Png,
    Obj,
    Gif,
    Apng,
    Mp4,
    Webm,
    Gltf,
    Usda,
}

impl Format {
    const NAMES: &'static str = "png, gif, apng, mp4, webm, gltf, obj, usda";

    fn parse(s: &str) -> Result<Format, Failure> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "png" => Format::Png,
            "obj" => Format::Obj,
            "gif" => Format::Gif,
            "apng" => Format::Apng,
            "mp4" => Format::Mp4,
            "webm" => Format::Webm,
            "gltf" | "glb" => Format::Gltf,
            "usda" | "usd" => Format::Usda,
            other => {
                return Err(Failure::input(format!(
                    "--format: unknown format {other:?} (known: {})",
                    Format::NAMES
                )));
            }
        })
    }

    /// Whether the format is one file per frame (shardable) rather than one per sequence.
    fn per_frame(self) -> bool {
        matches!(self, Format::Png | Format::Obj)
    }

    fn needs_images(self) -> bool {
        matches!(self, Format::Png | Format::Gif | Format::Apng | Format::Mp4 | Format::Webm)
    }
}

/// Parses `I/N` with `1 ≤ I ≤ N` (as farm managers number tasks) into the 0-based share.
fn parse_shard(spec: &str) -> Result<(usize, usize), Failure> {
    let bad = || {
        Failure::input(format!(
            "--shard {spec:?}: expected I/N with 1 ≤ I ≤ N (1/2 and 2/2 split in halves)"
        ))
    };
    let (i, n) = spec.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) =
        (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i == 0 || i > n {
        return Err(bad());
    }
    Ok((i - 1, n))
}

/// Share `i` of `n` of `frames`, contiguous: `frames[len·i/n .. len·(i+1)/n]`.
fn shard<T: Clone>(frames: &[T], i: usize, n: usize) -> Vec<T> {
    let len = frames.len();
    frames[len * i / n..len * (i + 1) / n].to_vec()
}

/// Progress on stderr: an indicatif bar on a terminal, `frame N/M` lines otherwise.
enum Progress {
    Bar(indicatif::ProgressBar),
    Lines { total: usize, quiet: bool },
}

impl Progress {
    fn new(total: usize, ctx: &Ctx) -> Progress {
        if std::io::stderr().is_terminal() && !ctx.quiet {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames  {elapsed} (eta {eta})  {msg}",
            ) {
                bar.set_style(style);
            }
            Progress::Bar(bar)
        } else {
            Progress::Lines { total, quiet: ctx.quiet }
        }
    }

    fn frame(&self, done: usize, frame: i64, what: &str) {
        match self {
            Progress::Bar(b) => {
                b.set_position(done as u64);
                b.set_message(format!("frame {frame} {what}"));
            }
            Progress::Lines { total, quiet } => {
                if !quiet {
                    eprintln!("frame {done}/{total} ({frame} {what})");
                }
            }
        }
    }

    fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = Arc::clone(&flag);
    // A second handler cannot be installed in one process (tests); rendering still works.
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
    flag
}

fn export_err(e: export::ExportError) -> Failure {
    Failure::input(e.to_string())
}

/// All objects with geometry merged in world space (for OBJ and USDA outputs).
fn world_mesh(frame: &scene::Frame) -> Option<geom::Mesh> {
    let mut positions = Vec::new();
    let mut polys: Vec<Vec<u32>> = Vec::new();
    for o in &frame.objects {
        if let Some(m) = &o.geometry {
            let base = positions.len() as u32;
            positions.extend(m.positions.iter().map(|p| o.world.transform_point3(*p)));
            polys.extend(m.faces().map(|f| f.iter().map(|i| i + base).collect::<Vec<u32>>()));
        }
    }
    (!polys.is_empty()).then(|| geom::Mesh::from_polygons(positions, &polys).ok()).flatten()
}

pub(crate) fn run(args: RenderArgs, ctx: &Ctx) -> Result<(), Failure> {
    let text = std::fs::read_to_string(&args.scene)
        .map_err(|e| Failure::input(format!("{}: {e}", args.scene.display())))?;
    let base = args.scene.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = args.scene.display().to_string();
    render_source(&args, &name, &text, &FsLoader { base }, ctx).map(|_| ())
}

/// Renders the scene `text` (called `name` in messages, assets through `loader`) as `args`
/// asks (`args.scene` is not read).
pub(crate) fn render_source(
    args: &RenderArgs,
    name: &str,
    text: &str,
    loader: &dyn scene::AssetLoader,
    ctx: &Ctx,
) -> Result<Rendered, Failure> {
    // --- everything that can be wrong with the request, before any work --------------------
    let mut formats: Vec<Format> =
        args.format.iter().map(|s| Format::parse(s)).collect::<Result<_, _>>()?;
    formats.sort_unstable();
    formats.dedup();
    if formats.is_empty() {
        return Err(Failure::input(format!("--format: give at least one of {}", Format::NAMES)));
    }
    if !(1..=8).contains(&args.supersample) {
        return Err(Failure::input(format!("--supersample {}: must be 1 to 8", args.supersample)));
    }
    let shard_spec = args.shard.as_deref().map(parse_shard).transpose()?;
    if shard_spec.is_some()
        && let Some(f) = formats.iter().find(|f| !f.per_frame())
    {
        return Err(Failure::input(format!(
            "--shard: {f:?} is one file for the whole sequence; shard png/obj sequences and \
                 make animations and scene files in one unsharded run"
        )));
    }
    if formats.iter().any(|f| matches!(f, Format::Mp4 | Format::Webm))
        && export::find_ffmpeg().is_none()
    {
        return Err(Failure::input(format!(
            "--format mp4/webm: ffmpeg was not found on PATH: {}",
            export::FFMPEG_HINT
        )));
    }
    let loaded = script::load_with(name, text, loader, &nodes::registry()).map_err(|f| {
        eprint!("{}", f.render());
        let n = f.diagnostics.len();
        Failure::input(format!("{name}: {n} error{}", if n == 1 { "" } else { "s" }))
    })?;
    let settings = loaded.scene.settings.clone();
    let (first, last) = (settings.start.ceil() as i64, settings.end.floor() as i64);
    let selected = match &args.frames {
        Some(spec) => parse_frame_list("--frames", spec)?,
        None => (first..=last).collect(),
    };
    if let Some(f) = selected.iter().find(|&&f| f < first || f > last) {
        return Err(Failure::input(format!(
            "--frames: frame {f} is outside the scene's frames {first}-{last}"
        )));
    }
    let frames = match shard_spec {
        Some((i, n)) => shard(&selected, i, n),
        None => selected,
    };
    std::fs::create_dir_all(&args.output).map_err(|e| {
        Failure::input(format!("{}: cannot create the output folder: {e}", args.output.display()))
    })?;
    let probe = args.output.join(".inbetween-write-test.part");
    std::fs::write(&probe, b"").map_err(|e| {
        Failure::input(format!("{}: the output folder is not writable: {e}", args.output.display()))
    })?;
    let _ = std::fs::remove_file(&probe);

    // --- render ----------------------------------------------------------------------------
    let interrupted = interrupt_flag();
    let mut evaluator = scene::Evaluator::new(loaded.scene);
    let style = render::FrameStyle {
        supersample: args.supersample,
        wireframe: args.wireframe.then_some(render::Wireframe::DEFAULT),
        size: args.size,
        ..render::FrameStyle::DEFAULT
    };
    let mut renderer = render::Renderer::new();
    let keep_images = formats
        .iter()
        .any(|f| matches!(f, Format::Gif | Format::Apng | Format::Mp4 | Format::Webm));
    let keep_frames = formats.iter().any(|f| matches!(f, Format::Gltf | Format::Usda));
    let mut images = Vec::new();
    let mut evaluated = Vec::new();
    let progress = Progress::new(frames.len(), ctx);
    let mut written = 0usize;
    let mut last_path: Option<PathBuf> = None;
    for (k, &f) in frames.iter().enumerate() {
        if interrupted.load(Ordering::SeqCst) {
            progress.finish();
            return Err(Failure::Interrupted(format!(
                "{written} of {} frames written{}; rerun with --no-overwrite to resume",
                frames.len(),
                last_path.map(|p| format!(", the last {}", p.display())).unwrap_or_default()
            )));
        }
        // Which per-frame files still need writing.
        let mut todo: Vec<(Format, PathBuf)> = Vec::new();
        for &fmt in formats.iter().filter(|f| f.per_frame()) {
            let path = frame_file(&args.output, f, if fmt == Format::Png { "png" } else { "obj" });
            let exists = path.metadata().is_ok_and(|m| m.len() > 0);
            if args.no_overwrite && exists {
                continue;
            }
            if args.placeholders {
                match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                    Ok(_) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                    Err(e) => return Err(Failure::input(format!("{}: {e}", path.display()))),
                }
            }
            todo.push((fmt, path));
        }
        if todo.is_empty() && !keep_images && !keep_frames {
            progress.frame(k + 1, f, "skipped");
            continue;
        }
        let frame =
            evaluator.evaluate(f as f64).map_err(|e| Failure::input(format!("frame {f}: {e}")))?;
        let image = if formats.iter().any(|f| f.needs_images())
            && (keep_images || todo.iter().any(|t| t.0 == Format::Png))
        {
            Some(
                frame_image(&mut renderer, &frame, &style)
                    .map_err(|e| Failure::input(format!("frame {f}: {e}")))?,
            )
        } else {
            None
        };
        for (fmt, path) in &todo {
            match fmt {
                Format::Png => {
                    let img =
                        image.as_ref().ok_or_else(|| Failure::internal("no image rendered"))?;
                    let bytes = inbetween_io::image::encode_png(img).map_err(Failure::internal)?;
                    export::write_bytes_atomic(path, &bytes)
                        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
                }
                Format::Obj => match world_mesh(&frame) {
                    Some(m) => export::save_obj(path, &m).map_err(export_err)?,
                    None => {
                        return Err(Failure::input(format!(
                            "frame {f}: the scene has no geometry for --format obj"
                        )));
                    }
                },
                _ => {}
            }
            written += 1;
            last_path = Some(path.clone());
        }
        if keep_images {
            images.extend(image);
        }
        if keep_frames {
            evaluated.push(frame);
        }
        progress.frame(k + 1, f, "done");
    }
    progress.finish();

    // --- whole-sequence outputs --------------------------------------------------------------
    let fps = settings.fps;
    let out = |name: &str| args.output.join(name);
    for fmt in &formats {
        let path = match fmt {
            Format::Gif => {
                let p = out("animation.gif");
                export::save_gif(&p, &images, fps).map_err(export_err)?;
                p
            }
            Format::Apng => {
                let p = out("animation.apng.png");
                export::save_apng(&p, &images, fps).map_err(export_err)?;
                p
            }
            Format::Mp4 | Format::Webm => {
                let (p, vf) = if *fmt == Format::Mp4 {
                    (out("animation.mp4"), export::VideoFormat::Mp4)
                } else {
                    (out("animation.webm"), export::VideoFormat::WebM)
                };
                export::encode_video(&p, &images, fps, vf).map_err(export_err)?;
                p
            }
            Format::Gltf => {
                let p = out("scene.glb");
                export::scene_document(evaluator.scene(), &evaluated)
                    .map_err(export_err)?
                    .save_glb(&p)
                    .map_err(export_err)?;
                p
            }
            Format::Usda => {
                let p = out("points.usda");
                let meshes: Vec<geom::Mesh> = evaluated.iter().filter_map(world_mesh).collect();
                let Some(first_mesh) = meshes.first() else {
                    return Err(Failure::input("--format usda: the scene has no geometry"));
                };
                let times: Vec<f64> = evaluated.iter().map(|f| f.frame).collect();
                let positions: Vec<Vec<geom::DVec3>> =
                    meshes.iter().map(|m| m.positions.clone()).collect();
                let cache = export::PointCache {
                    name: "points",
                    mesh: first_mesh,
                    frames: &times,
                    positions: &positions,
                    fps,
                };
                export::save_point_cache(&p, &cache).map_err(export_err)?;
                p
            }
            Format::Png | Format::Obj => continue,
        };
        ctx.info(format!("wrote {}", path.display()));
    }
    ctx.info(format!("{written} frame file(s) written to {}", args.output.display()));
    Ok(Rendered { frames, images })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_contiguously_and_cover_everything() {
        let frames: Vec<i64> = (1..=10).collect();
        let parts: Vec<Vec<i64>> = (0..3).map(|i| shard(&frames, i, 3)).collect();
        assert_eq!(parts, vec![vec![1, 2, 3], vec![4, 5, 6], vec![7, 8, 9, 10]]);
        assert_eq!(parse_shard("3/8").unwrap(), (2, 8));
        assert_eq!(parse_shard("2/2").unwrap(), (1, 2));
        for bad in ["9/8", "0/8", "1", "a/2", "0/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
        assert!(Format::parse("tiff").is_err());
        assert_eq!(Format::parse("GLB").unwrap(), Format::Gltf);
    }
}
