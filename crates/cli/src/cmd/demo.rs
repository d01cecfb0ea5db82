//! `inbetween demo -o out/`: a showcase of the techniques, rendered from scenes built into the
//! binary (their sources are `examples/demo/*.inb`; `inbetween render examples/demo/ball.inb`
//! renders one of them the same way).
//!
//! Each shot goes through `inbetween render`'s code path into `out/<shot>/`: PNG frames
//! `frame_####.png`, `animation.gif`, `animation.mp4` (when `ffmpeg` is on `PATH`; otherwise the
//! install hint is printed and the GIF stands in), `scene.glb` (3D shots), a contact sheet
//! `sheet.png` and a copy of the scene source; `out/index.html` is a contact page linking
//! everything. The 2D in-betweening shot (the egg splat) is drawn by the `tween2d` crate from
//! its key drawings and goes through the same image outputs. Outputs are deterministic: the same bytes at any thread count (the MP4 depends
//! on the local ffmpeg).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use crate::cmd::render::{RenderArgs, render_source};
use crate::frames::frame_file;
use crate::{Ctx, Failure};

/// `inbetween demo ...`
#[derive(Args, Debug)]
pub(crate) struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(short, long, default_value = "demo")]
    pub(crate) output: PathBuf,
    /// Only these shots, comma-separated (see --list).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub(crate) shots: Vec<String>,
    /// A fast preview: every fourth frame at half size, no supersampling.
    #[arg(long)]
    pub(crate) quick: bool,
    /// List the shots and exit.
    #[arg(long)]
    pub(crate) list: bool,
}

/// One shot of the demo: a scene built into the binary.
struct Shot {
    /// Folder name and `--shots` name.
    name: &'static str,
    /// Heading on the contact page.
    title: &'static str,
    /// What it shows.
    about: &'static str,
    /// What is rendered.
    source: Source,
    /// Whether the shot is 3D (gets a glTF file).
    gltf: bool,
}

/// Where a shot's frames come from.
enum Source {
    /// A scene (`examples/demo/<name>.inb`), rendered by `inbetween render`'s code path.
    Scene(&'static str),
    /// The 2D in-betweening example of the `tween2d` crate (egg splat, Parent Fig. 4.3),
    /// drawn by that crate; its keys are JSON, not a scene.
    Tween2d,
}

impl Shot {
    /// The file name of the shot's source, copied next to its outputs.
    fn source_file(&self) -> String {
        match self.source {
            Source::Scene(_) => format!("{}.inb", self.name),
            Source::Tween2d => "egg_splat.json".into(),
        }
    }

    /// The source text.
    fn source_text(&self) -> &'static str {
        match self.source {
            Source::Scene(s) => s,
            Source::Tween2d => tween2d::examples::EGG_SPLAT_JSON,
        }
    }
}

/// The shots, in page order.
const SHOTS: &[Shot] = &[
    Shot {
        name: "ball",
        title: "Bouncing ball with squash and stretch",
        about: "Key frames (§4.1): parabolic arcs from eased spans, the scale keyed against the bounce.",
        source: Source::Scene(include_str!("../../../../examples/demo/ball.inb")),
        gltf: true,
    },
    Shot {
        name: "maya",
        title: "The chapter's Maya expression",
        about: "§4.2.2 as printed: the sphere circles, the slab's rotation follows its depth.",
        source: Source::Scene(include_str!("../../../../examples/demo/maya.inb")),
        gltf: true,
    },
    Shot {
        name: "anima",
        title: "ANIMA II statements",
        about: "§4.2.1: set position, set rotation, change position, change rotation, exactly as printed.",
        source: Source::Scene(include_str!("../../../../examples/demo/anima.inb")),
        gltf: true,
    },
    Shot {
        name: "deform",
        title: "Deformers",
        about: "§4.3: a SimpleDeform twist, a Bernstein FFD lattice with moving control points, Barr's bend; all scene nodes driven by channels.",
        source: Source::Scene(include_str!("../../../../examples/demo/deform.inb")),
        gltf: true,
    },
    Shot {
        name: "shape",
        title: "3D shape interpolation",
        about: "§4.4: a cube becomes a bunny-like blob through certified sphere maps and a merged topology.",
        source: Source::Scene(include_str!("../../../../examples/demo/shape.inb")),
        gltf: true,
    },
    Shot {
        name: "morph",
        title: "2D image morph",
        about: "§4.5: a Beier–Neely feature-line morph between two procedural images.",
        source: Source::Scene(include_str!("../../../../examples/demo/morph.inb")),
        gltf: false,
    },
    Shot {
        name: "face",
        title: "Facial blend shapes",
        about: "§4.3: smile, blink and jaw targets and a smile × jaw corrective on a procedural head, weights keyed.",
        source: Source::Scene(include_str!("../../../../examples/demo/face.inb")),
        gltf: true,
    },
    Shot {
        name: "egg",
        title: "2D key-frame in-betweening: the egg splat",
        about: "§4.1, Fig. 4.3: an egg outline flies to a wall and splats; in-betweens from three key drawings with a moving-point constraint.",
        source: Source::Tween2d,
        gltf: false,
    },
];

/// Frames per second of the egg-splat example (its keys are in frames at 24 fps).
const TWEEN2D_FPS: f64 = 24.0;

/// What one rendered shot left in its folder, for the page.
struct Done {
    shot: &'static Shot,
    frames: Vec<i64>,
    mp4: bool,
}

pub(crate) fn run(args: DemoArgs, ctx: &Ctx) -> Result<(), Failure> {
    if args.list {
        let mut s = String::new();
        for shot in SHOTS {
            let _ = writeln!(s, "{:8} {}", shot.name, shot.title);
        }
        return crate::output::print(&s);
    }
    let shots: Vec<&'static Shot> = if args.shots.is_empty() {
        SHOTS.iter().collect()
    } else {
        let mut v = Vec::new();
        for name in &args.shots {
            let shot = SHOTS.iter().find(|s| s.name == name.trim()).ok_or_else(|| {
                let names: Vec<&str> = SHOTS.iter().map(|s| s.name).collect();
                Failure::input(format!(
                    "--shots: no shot called {name:?} (shots: {})",
                    names.join(", ")
                ))
            })?;
            if !v.iter().any(|s: &&Shot| s.name == shot.name) {
                v.push(shot);
            }
        }
        v
    };
    std::fs::create_dir_all(&args.output).map_err(|e| {
        Failure::input(format!("{}: cannot create the output folder: {e}", args.output.display()))
    })?;
    let ffmpeg = export::find_ffmpeg().is_some();
    if !ffmpeg {
        ctx.info(format!(
            "ffmpeg was not found on PATH, so no MP4 is made (the GIFs stand in): {}",
            export::FFMPEG_HINT
        ));
    }
    let started = Instant::now();
    let mut done = Vec::new();
    for shot in shots {
        done.push(render_shot(shot, &args, ffmpeg, ctx)?);
    }
    let page = args.output.join("index.html");
    export::write_bytes_atomic(&page, index_html(&done, args.quick).as_bytes())
        .map_err(|e| Failure::input(format!("{}: {e}", page.display())))?;
    let frames: usize = done.iter().map(|d| d.frames.len()).sum();
    ctx.info(format!(
        "demo: {} shots, {frames} frames in {:.1} s; open {}",
        done.len(),
        started.elapsed().as_secs_f64(),
        page.display()
    ));
    Ok(())
}

/// Renders one shot into `out/<name>/` through `inbetween render`'s code path.
fn render_shot(
    shot: &'static Shot,
    args: &DemoArgs,
    ffmpeg: bool,
    ctx: &Ctx,
) -> Result<Done, Failure> {
    let t0 = Instant::now();
    let dir = args.output.join(shot.name);
    let file = shot.source_file();
    let (frames, images) = match shot.source {
        Source::Scene(text) => render_scene_shot(shot, text, &file, &dir, args, ffmpeg)?,
        Source::Tween2d => render_tween2d_shot(&dir, args, ffmpeg)?,
    };
    // The source, so the page's links work offline.
    let src = dir.join(&file);
    export::write_bytes_atomic(&src, shot.source_text().as_bytes())
        .map_err(|e| Failure::input(format!("{}: {e}", src.display())))?;
    // A contact sheet of up to eight frames, evenly spaced.
    let n = images.len();
    let picks: Vec<usize> =
        if n <= 8 { (0..n).collect() } else { (0..8).map(|i| i * (n - 1) / 7).collect() };
    let tiles: Vec<geom::Raster> = picks.iter().map(|&i| images[i].clone()).collect();
    let labels: Vec<String> = picks.iter().map(|&i| format!("frame {}", frames[i])).collect();
    let sheet = render::contact_sheet(&tiles, &labels, &render::SheetOptions::DEFAULT)
        .map_err(|e| Failure::internal(format!("{}: contact sheet: {e}", shot.name)))?;
    let sheet_path = dir.join("sheet.png");
    let bytes = inbetween_io::image::encode_png(&sheet).map_err(Failure::internal)?;
    export::write_bytes_atomic(&sheet_path, &bytes)
        .map_err(|e| Failure::input(format!("{}: {e}", sheet_path.display())))?;
    ctx.info(format!(
        "{:8} {} frames, {:.2} s → {}",
        shot.name,
        frames.len(),
        t0.elapsed().as_secs_f64(),
        dir.display()
    ));
    Ok(Done { shot, frames, mp4: ffmpeg })
}

/// A scene shot through `inbetween render`'s code path: the frame numbers and images.
fn render_scene_shot(
    shot: &Shot,
    text: &str,
    file: &str,
    dir: &Path,
    args: &DemoArgs,
    ffmpeg: bool,
) -> Result<(Vec<i64>, Vec<geom::Raster>), Failure> {
    let loader = scene::NoAssets;
    // The scene's frame range and size, for --quick.
    let loaded = script::load_with(file, text, &loader, &nodes::registry())
        .map_err(|f| Failure::internal(format!("demo scene {file}: {}", f.render())))?;
    let s = &loaded.scene.settings;
    let (first, last) = (s.start.ceil() as i64, s.end.floor() as i64);
    let (w, h) = s.image_size;
    let mut formats = vec!["png".to_string(), "gif".to_string()];
    if ffmpeg {
        formats.push("mp4".into());
    }
    if shot.gltf {
        formats.push("gltf".into());
    }
    let render_args = RenderArgs {
        scene: PathBuf::from(file),
        output: dir.to_path_buf(),
        frames: args.quick.then(|| format!("{first}-{last}x4")),
        shard: None,
        no_overwrite: false,
        placeholders: false,
        format: formats,
        supersample: if args.quick { 1 } else { 2 },
        wireframe: false,
        size: args.quick.then(|| ((w / 2).max(2) & !1, (h / 2).max(2) & !1)),
    };
    let quiet = Ctx { quiet: true, verbose: 0 };
    let rendered = render_source(&render_args, file, text, &loader, &quiet)?;
    Ok((rendered.frames, rendered.images))
}

/// The egg splat of the `tween2d` crate: 24 frames (every fourth with `--quick`) drawn by that
/// crate, written as PNG frames, GIF and MP4 like a scene shot.
fn render_tween2d_shot(
    dir: &Path,
    args: &DemoArgs,
    ffmpeg: bool,
) -> Result<(Vec<i64>, Vec<geom::Raster>), Failure> {
    let all: Vec<i64> = (1..=24).collect();
    let frames: Vec<i64> = if args.quick { all.iter().copied().step_by(4).collect() } else { all };
    let images = tween2d::examples::egg_splat_frames(24, &tween2d::DrawOptions::DEFAULT)
        .map_err(|e| Failure::internal(format!("egg splat: {e}")))?;
    let images: Vec<geom::Raster> =
        frames.iter().map(|&f| images[(f - 1) as usize].clone()).collect();
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    let err = |p: &Path, e: String| Failure::input(format!("{}: {e}", p.display()));
    for (&f, img) in frames.iter().zip(&images) {
        let p = frame_file(dir, f, "png");
        let bytes = inbetween_io::image::encode_png(img).map_err(Failure::internal)?;
        export::write_bytes_atomic(&p, &bytes).map_err(|e| err(&p, e.to_string()))?;
    }
    let gif = dir.join("animation.gif");
    export::save_gif(&gif, &images, TWEEN2D_FPS).map_err(|e| err(&gif, e.to_string()))?;
    if ffmpeg {
        let mp4 = dir.join("animation.mp4");
        export::encode_video(&mp4, &images, TWEEN2D_FPS, export::VideoFormat::Mp4)
            .map_err(|e| err(&mp4, e.to_string()))?;
    }
    Ok((frames, images))
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A path relative to the page, with `/` separators.
fn rel(path: &Path) -> String {
    path.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
}

/// The contact page. It holds no time stamps or timings, so two runs give the same bytes.
fn index_html(done: &[Done], quick: bool) -> String {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>inbetween demo</title>\n<style>\n\
         body { background: #1b1b1f; color: #ddd; font: 15px/1.45 system-ui, sans-serif; margin: 2em; }\n\
         h1 { font-weight: 600; } h2 { margin-bottom: 0.2em; } a { color: #8cf; }\n\
         section { margin: 2.5em 0; } .row { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }\n\
         video, img { max-width: 100%; border: 1px solid #333; } .sheet { max-width: 960px; }\n\
         nav a { margin-right: 1em; } .links a { margin-right: 1em; }\n\
         </style>\n</head>\n<body>\n<h1>inbetween demo</h1>\n",
    );
    let _ = writeln!(
        h,
        "<p>Every shot below was rendered by <code>inbetween demo</code> from a scene file built into \
         the binary (<code>examples/demo/</code>); render one yourself with <code>inbetween render \
         examples/demo/ball.inb --format png,gif,mp4,gltf</code>.{}</p>",
        if quick {
            " This is a <code>--quick</code> preview (every fourth frame, half size)."
        } else {
            ""
        }
    );
    h.push_str("<nav>");
    for d in done {
        let _ = write!(h, "<a href=\"#{0}\">{1}</a>", d.shot.name, esc(d.shot.title));
    }
    h.push_str("</nav>\n");
    for d in done {
        let name = d.shot.name;
        let first = d.frames.first().copied().unwrap_or(1);
        let mid = d.frames.get(d.frames.len() / 2).copied().unwrap_or(first);
        let poster = rel(&frame_file(Path::new(name), mid, "png"));
        let first_png = rel(&frame_file(Path::new(name), first, "png"));
        let _ = writeln!(
            h,
            "<section id=\"{name}\">\n<h2>{}</h2>\n<p>{} {} frames.</p>\n<div class=\"row\">",
            esc(d.shot.title),
            esc(d.shot.about),
            d.frames.len()
        );
        if d.mp4 {
            let _ = writeln!(
                h,
                "<video src=\"{name}/animation.mp4\" poster=\"{poster}\" controls loop muted autoplay playsinline></video>"
            );
        } else {
            let _ = writeln!(h, "<img src=\"{name}/animation.gif\" alt=\"{}\">", esc(d.shot.title));
        }
        let _ = writeln!(
            h,
            "<img class=\"sheet\" src=\"{name}/sheet.png\" alt=\"contact sheet of {}\">\n</div>",
            esc(d.shot.title)
        );
        let _ = write!(
            h,
            "<p class=\"links\"><a href=\"{first_png}\">PNG frames</a><a href=\"{name}/animation.gif\">GIF</a>"
        );
        if d.mp4 {
            let _ = write!(h, "<a href=\"{name}/animation.mp4\">MP4</a>");
        }
        if d.shot.gltf {
            let _ = write!(h, "<a href=\"{name}/scene.glb\">glTF (.glb)</a>");
        }
        let what = match d.shot.source {
            Source::Scene(_) => "scene source",
            Source::Tween2d => "key drawings (JSON)",
        };
        let _ =
            writeln!(h, "<a href=\"{name}/{}\">{what}</a></p>\n</section>", d.shot.source_file());
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shot_loads_with_the_full_registry() {
        for shot in SHOTS {
            let Source::Scene(text) = shot.source else { continue };
            let file = shot.source_file();
            let loaded = script::load_with(&file, text, &scene::NoAssets, &nodes::registry())
                .unwrap_or_else(|f| panic!("{file}: {}", f.render()));
            assert!(loaded.scene.settings.end > loaded.scene.settings.start, "{file}");
        }
        let names: Vec<&str> = SHOTS.iter().map(|s| s.name).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "unique shot names");
    }

    #[test]
    fn the_page_escapes_and_links_every_output() {
        let d = Done { shot: &SHOTS[0], frames: vec![1, 5, 9], mp4: false };
        let page = index_html(&[d], true);
        for needle in [
            "ball/animation.gif",
            "ball/sheet.png",
            "ball/scene.glb",
            "ball/ball.inb",
            "ball/frame_0001.png",
        ] {
            assert!(page.contains(needle), "{needle}");
        }
        assert!(!page.contains("animation.mp4"));
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
