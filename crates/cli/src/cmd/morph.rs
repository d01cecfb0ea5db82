//! `inbetween morph A.png B.png --lines lines.json | --mesh mesh.json --frames 30 -o out/`:
//! the 2D image morphs of §4.5 (Beier–Neely feature lines, two-pass mesh warp).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use geom::Raster;
use morph::project::{Correspondence, Project};
use morph::{Antialias, BlendSpace, Curve, DissolveMap, Fit, LineInterpolation, Sampling};

use crate::{Ctx, Failure};

/// `inbetween morph ...`
#[derive(Args, Debug)]
#[command(after_help = "\
The JSON is the reference scripts' format (centre coordinates: pixel (row i, column j) has its
centre at (j, i), y down): {\"a\", \"b\", \"p\", \"t\", \"frames\", \"interpolation\", \"dissolve\",
\"pairs\": [{\"src\": [[x,y],[x,y]], \"dst\": [[x,y],[x,y]], \"a\"?, \"b\"?, \"p\"?}]} for lines,
{\"src_mesh\": [[[x,y],..],..], \"dst_mesh\": .., \"filter\": \"linear\"|\"box\"} for meshes, or
\"keys\": [{\"frame\": f, \"pairs\"|\"src_mesh\"+\"dst_mesh\": ..}] for animated sequences (then A and
B may be printf patterns such as in/A_%04d.png, read per frame). Flags override the JSON.

Examples:
  inbetween morph face.png cat.png --lines lines.json --frames 30 -o out/
  inbetween morph face.png cat.png --mesh mesh.json --t 0.5 -o half.png
  inbetween morph a.png b.png --lines l.json --frames 60 --dissolve sigmoid:8 --supersample 2 -o out/
  inbetween morph a.png b.png --mesh m.json --frames 48 --format png,gif,apng,mp4 --fps 24 -o out/")]
pub(crate) struct MorphArgs {
    /// Image A (the first frame): PNG or JPEG, or a printf pattern for a sequence.
    a: String,
    /// Image B (the last frame).
    b: String,
    /// Feature-line pairs (JSON): a Beier–Neely morph.
    #[arg(long, value_name = "LINES.json", conflicts_with = "mesh")]
    lines: Option<PathBuf>,
    /// Mesh pair (JSON): a two-pass mesh morph.
    #[arg(long, value_name = "MESH.json")]
    mesh: Option<PathBuf>,
    /// Number of frames: t = k/(N−1), the first is A and the last is B.
    #[arg(long, value_name = "N", conflicts_with = "t")]
    frames: Option<u32>,
    /// One frame at this time in [0, 1]; `-o` is then the image file.
    #[arg(long, value_name = "T")]
    t: Option<f64>,
    /// Output folder (with --frames; `frame_0001.png` …) or image file (with --t).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Outputs of a sequence, comma-separated: `png` or `jpg` (one file per frame,
    /// `frame_0001.png` …), `gif` (`morph.gif`), `apng` (`morph.apng.png`), `mp4`
    /// (`morph.mp4`, needs ffmpeg on PATH).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "png", value_name = "LIST")]
    format: Vec<FrameFormat>,
    /// Frame rate of the gif, apng and mp4 outputs.
    #[arg(long, default_value_t = 24.0, value_name = "FPS")]
    fps: f64,
    /// Weight constant a (pixels).
    #[arg(long)]
    a_weight: Option<f64>,
    /// Weight exponent b.
    #[arg(long)]
    b_weight: Option<f64>,
    /// Weight length exponent p.
    #[arg(long)]
    p_weight: Option<f64>,
    /// Line interpolation.
    #[arg(long, value_enum)]
    interp: Option<Interp>,
    /// Dissolve curve: linear, smoothstep, sigmoid or sigmoid:K, power:G.
    #[arg(long, value_name = "CURVE")]
    dissolve: Option<String>,
    /// Warp curve: linear, smoothstep, sigmoid or sigmoid:K, power:G.
    #[arg(long, value_name = "CURVE")]
    warp_curve: Option<String>,
    /// Grey PNG of per-pixel dissolve delays (0 = early, 1 = late).
    #[arg(long, value_name = "MAP.png")]
    dissolve_map: Option<PathBuf>,
    /// Largest dissolve delay, in [0, 1).
    #[arg(long, value_name = "D")]
    max_delay: Option<f64>,
    /// S×S supersampling (lines).
    #[arg(long, value_name = "S")]
    supersample: Option<u32>,
    /// The pixel-corner footprint (area) filter instead of point samples (lines).
    #[arg(long)]
    footprint: bool,
    /// Bicubic instead of bilinear sampling (lines).
    #[arg(long)]
    bicubic: bool,
    /// Lines farther than this (pixels) get no weight.
    #[arg(long, value_name = "PX")]
    cutoff: Option<f64>,
    /// Blend in linear light instead of sRGB.
    #[arg(long)]
    linear_light: bool,
    /// Dissolve alpha-premultiplied colour (transparent pixels do not bleed their colour)
    /// instead of lerping every channel on its own as the references do.
    #[arg(long)]
    premultiplied: bool,
    /// What to do when B's size differs from A's.
    #[arg(long, value_enum, default_value = "error")]
    fit: FitArg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, ValueEnum)]
enum FrameFormat {
    Png,
    Jpg,
    Gif,
    Apng,
    Mp4,
}

impl FrameFormat {
    /// One file per frame (else one file for the whole sequence).
    fn per_frame(self) -> bool {
        matches!(self, FrameFormat::Png | FrameFormat::Jpg)
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Interp {
    Endpoints,
    Center,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FitArg {
    Error,
    Stretch,
    Crop,
    Letterbox,
}

fn curve(flag: &str, text: &str) -> Result<Curve, Failure> {
    Curve::parse(text).map_err(|e| Failure::input(format!("{flag}: {e}")))
}

/// `A_%04d.png` with frame 7 → `A_0007.png`; other paths are returned as they are.
fn frame_image_path(pattern: &str, frame: u32) -> PathBuf {
    if let Some(start) = pattern.find('%')
        && let Some(end) = pattern[start..].find('d')
    {
        let spec = &pattern[start + 1..start + end];
        let width: usize = spec.trim_start_matches('0').parse().unwrap_or(0);
        let num = if spec.starts_with('0') {
            format!("{frame:0width$}")
        } else {
            format!("{frame:width$}")
        };
        return PathBuf::from(format!(
            "{}{}{}",
            &pattern[..start],
            num,
            &pattern[start + end + 1..]
        ));
    }
    PathBuf::from(pattern)
}

fn read_image(path: &Path) -> Result<Raster, Failure> {
    Ok(inbetween_io::image::read(path, &inbetween_io::Limits::DEFAULT)?)
}

pub(crate) fn run(args: MorphArgs, ctx: &Ctx) -> Result<(), Failure> {
    let spec_path = match (&args.lines, &args.mesh) {
        (Some(p), None) | (None, Some(p)) => p.clone(),
        _ => {
            return Err(Failure::input(
                "give exactly one of --lines LINES.json or --mesh MESH.json",
            ));
        }
    };
    let text = std::fs::read_to_string(&spec_path)
        .map_err(|e| Failure::input(format!("{}: cannot read: {e}", spec_path.display())))?;
    let mut project = Project::from_json(&text)
        .map_err(|e| Failure::input(format!("{}: {e}", spec_path.display())))?;
    let is_mesh =
        matches!(project.correspondence, Correspondence::Mesh(..) | Correspondence::MeshKeys(..));
    if args.mesh.is_some() && !is_mesh {
        return Err(Failure::input(format!(
            "{}: --mesh needs \"src_mesh\"/\"dst_mesh\"",
            spec_path.display()
        )));
    }
    if args.lines.is_some() && is_mesh {
        return Err(Failure::input(format!(
            "{}: --lines needs \"pairs\" or line \"keys\"",
            spec_path.display()
        )));
    }
    // Flags override the JSON.
    let w = &mut project.field.weights;
    w.a = args.a_weight.unwrap_or(w.a);
    w.b = args.b_weight.unwrap_or(w.b);
    w.p = args.p_weight.unwrap_or(w.p);
    w.validate().map_err(|e| Failure::input(format!("--a-weight/--b-weight/--p-weight: {e}")))?;
    if let Some(i) = args.interp {
        project.interpolation = match i {
            Interp::Endpoints => LineInterpolation::Endpoints,
            Interp::Center => LineInterpolation::CenterAngleLength,
        };
    }
    if let Some(d) = &args.dissolve {
        project.dissolve = curve("--dissolve", d)?;
    }
    if let Some(d) = &args.warp_curve {
        project.warp_curve = curve("--warp-curve", d)?;
    }
    if let Some(s) = args.supersample {
        project.field.antialias = Antialias::Supersample(s);
    }
    if args.footprint {
        project.field.antialias = Antialias::Footprint;
    }
    if args.bicubic {
        project.field.sampling = Sampling::Bicubic;
    }
    if args.cutoff.is_some() {
        project.field.cutoff = args.cutoff;
    }
    if args.linear_light {
        project.blend = BlendSpace::Linear.with_premultiplied(project.blend.is_premultiplied());
    }
    if args.premultiplied {
        project.blend = project.blend.with_premultiplied(true);
    }
    project.field.validate().map_err(|e| {
        Failure::input(format!(
            "warp options (--supersample, --cutoff, or {}): {e}",
            spec_path.display()
        ))
    })?;
    if is_mesh {
        // A malformed grid is reported before anything is written.
        project
            .grid_morph(0.0)
            .map_err(|e| Failure::input(format!("{}: {e}", spec_path.display())))?;
    }
    let max_delay = args.max_delay.unwrap_or(project.max_delay);
    let fit = match args.fit {
        FitArg::Error => Fit::Error,
        FitArg::Stretch => Fit::Stretch,
        FitArg::Crop => Fit::Crop,
        FitArg::Letterbox => Fit::Letterbox([0.0, 0.0, 0.0, 1.0]),
    };
    let delay_map =
        match args.dissolve_map.clone().or_else(|| project.dissolve_map.clone().map(PathBuf::from))
        {
            Some(p) => {
                let img = read_image(&p)?;
                Some(
                    DissolveMap::from_grey(&img, max_delay)
                        .map_err(|e| Failure::input(format!("{}: {e}", p.display())))?,
                )
            }
            None => None,
        };

    let (times, single) = match (args.frames, args.t) {
        (Some(0), _) => return Err(Failure::input("--frames: must be at least 1")),
        (Some(n), None) => (
            (0..n)
                .map(|k| if n == 1 { 0.0 } else { k as f64 / (n - 1) as f64 })
                .collect::<Vec<_>>(),
            false,
        ),
        (None, Some(t)) if t.is_finite() && (0.0..=1.0).contains(&t) => (vec![t], true),
        (None, Some(t)) => return Err(Failure::input(format!("--t {t}: must be in [0, 1]"))),
        (None, None) if project.frames > 1 => {
            ((0..project.frames).map(|k| project.time_of(k)).collect(), false)
        }
        (None, None) => (vec![project.t], true),
        (Some(_), Some(_)) => return Err(Failure::input("give --frames or --t, not both")),
    };
    let mut formats = args.format.clone();
    formats.sort_unstable();
    formats.dedup();
    if single && formats.iter().any(|f| !f.per_frame()) {
        return Err(Failure::input(
            "--format gif/apng/mp4: animations need --frames N (with --t, -o is one image file)",
        ));
    }
    if !(args.fps > 0.0 && args.fps.is_finite()) {
        return Err(Failure::input(format!("--fps {}: must be positive", args.fps)));
    }
    if formats.contains(&FrameFormat::Mp4) && export::find_ffmpeg().is_none() {
        return Err(Failure::input(format!(
            "--format mp4: ffmpeg was not found on PATH: {}",
            export::FFMPEG_HINT
        )));
    }
    let keep_images = formats.iter().any(|f| !f.per_frame());
    let mut images = Vec::new();
    if !single {
        std::fs::create_dir_all(&args.output).map_err(|e| {
            Failure::input(format!("{}: cannot create the folder: {e}", args.output.display()))
        })?;
    }
    let n = times.len();
    let mut warned = false;
    // Frames are encoded and written on a second thread while the next one is computed (at
    // most two waiting: memory stays O(width × height)); the first write error stops the loop.
    let (tx, rx) = std::sync::mpsc::sync_channel::<(PathBuf, Raster)>(2);
    std::thread::scope(|scope| -> Result<(), Failure> {
        let writer = scope.spawn(move || -> Result<(), Failure> {
            for (path, image) in rx {
                inbetween_io::image::write(&path, &image)?;
            }
            Ok(())
        });
        let computed = (|| -> Result<(), Failure> {
            // A still image given for every frame is read (and fitted) once.
            let mut last_a: Option<(PathBuf, Raster)> = None;
            let mut last_b: Option<(PathBuf, Raster)> = None;
            for (k, &t) in times.iter().enumerate() {
                let frame = k as u32;
                let pa = frame_image_path(&args.a, frame);
                if last_a.as_ref().is_none_or(|(p, _)| *p != pa) {
                    let image = read_image(&pa)?;
                    last_a = Some((pa, image));
                    last_b = None;
                }
                let a = &last_a.as_ref().expect("read above").1;
                let pb = frame_image_path(&args.b, frame);
                if last_b.as_ref().is_none_or(|(p, _)| *p != pb) {
                    let b = read_image(&pb)?;
                    let b = morph::fit_to(&b, a.width(), a.height(), fit)
                        .map_err(|e| Failure::input(format!("{}: {e}", args.b)))?;
                    last_b = Some((pb, b));
                }
                let b = &last_b.as_ref().expect("read above").1;
                if let Some((w, h)) = project.size
                    && (w, h) != (a.width(), a.height())
                    && !warned
                {
                    ctx.info(format!(
                        "warning: {} declares {w}×{h} but the images are {}×{}",
                        spec_path.display(),
                        a.width(),
                        a.height()
                    ));
                }
                let image = if let Some(mut m) = project.feature_morph(frame as f64) {
                    m.dissolve.map = delay_map.clone();
                    let f = m
                        .frame(a, b, t)
                        .map_err(|e| Failure::input(format!("{}: {e}", spec_path.display())))?;
                    if !warned {
                        for issue in &f.issues {
                            ctx.info(format!("warning: {issue}"));
                        }
                    }
                    f.image
                } else {
                    let mut m = project
                        .grid_morph(frame as f64)
                        .map_err(|e| Failure::input(format!("{}: {e}", spec_path.display())))?;
                    m.dissolve.map = delay_map.clone();
                    if !warned {
                        for (name, g) in [("A", &m.a), ("B", &m.b)] {
                            let folds = g.folded_cells();
                            if !folds.is_empty() {
                                ctx.info(format!(
                                    "warning: mesh {name} folds in {} cell(s), first at {:?}",
                                    folds.len(),
                                    folds[0]
                                ));
                            }
                        }
                    }
                    let f = m
                        .frame(a, b, t)
                        .map_err(|e| Failure::input(format!("{}: {e}", spec_path.display())))?;
                    if !warned {
                        for issue in &f.issues {
                            ctx.info(format!("warning: {issue}"));
                        }
                    }
                    f.image
                };
                warned = true;
                if single {
                    inbetween_io::image::write(&args.output, &image)?;
                } else {
                    let paths: Vec<PathBuf> = formats
                        .iter()
                        .filter(|f| f.per_frame())
                        .map(|f| {
                            let ext = if *f == FrameFormat::Png { "png" } else { "jpg" };
                            args.output.join(format!("frame_{:04}.{ext}", k + 1))
                        })
                        .collect();
                    // The last file of the frame takes the image itself (unless it is kept).
                    let mut image = Some(image);
                    let mut paths = paths.into_iter().peekable();
                    while let Some(path) = paths.next() {
                        ctx.debug(format!("frame {}/{n} t={t:.4}: {}", k + 1, path.display()));
                        let img = match image.take() {
                            Some(im) if paths.peek().is_none() && !keep_images => im,
                            Some(im) => image.insert(im).clone(),
                            None => break,
                        };
                        if tx.send((path, img)).is_err() {
                            // The writer stopped on an error, which its join reports.
                            return Ok(());
                        }
                    }
                    if let (true, Some(image)) = (keep_images, image) {
                        images.push(image);
                    }
                    continue;
                }
                if keep_images {
                    images.push(image);
                }
            }
            Ok(())
        })();
        drop(tx);
        let written = writer.join().map_err(|_| Failure::internal("the frame writer panicked"))?;
        computed.and(written)
    })?;
    let export_err =
        |p: &Path, e: export::ExportError| Failure::input(format!("{}: {e}", p.display()));
    for f in &formats {
        let p = match f {
            FrameFormat::Png | FrameFormat::Jpg => continue,
            FrameFormat::Gif => args.output.join("morph.gif"),
            FrameFormat::Apng => args.output.join("morph.apng.png"),
            FrameFormat::Mp4 => args.output.join("morph.mp4"),
        };
        match f {
            FrameFormat::Gif => export::save_gif(&p, &images, args.fps),
            FrameFormat::Apng => export::save_apng(&p, &images, args.fps),
            _ => export::encode_video(&p, &images, args.fps, export::VideoFormat::Mp4),
        }
        .map_err(|e| export_err(&p, e))?;
        ctx.debug(format!("wrote {}", p.display()));
    }
    ctx.info(if single {
        format!("wrote {}", args.output.display())
    } else {
        let names: Vec<String> = formats.iter().map(|f| format!("{f:?}").to_lowercase()).collect();
        format!("wrote {n} frames ({}) to {}", names.join(", "), args.output.display())
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printf_patterns() {
        assert_eq!(frame_image_path("in/A_%04d.png", 7), PathBuf::from("in/A_0007.png"));
        assert_eq!(frame_image_path("in/A_%d.png", 12), PathBuf::from("in/A_12.png"));
        assert_eq!(frame_image_path("in/A.png", 3), PathBuf::from("in/A.png"));
    }
}
