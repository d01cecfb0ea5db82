//! `inbetween eval scene.inb` and `inbetween check scene.inb`: load a `.inb` scene, print
//! channel values per frame (JSON or CSV), or only validate it.
//!
//! Errors of the scene print with file, line, column, the source line and a caret; the exit
//! code is then 2.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use inbetween_io::push_f64;
use scene::ChannelId;

use crate::loader::FsLoader;
use crate::output::print;
use crate::{Ctx, Failure};

/// Output formats of `eval`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum EvalFormat {
    /// `{"frames": [...], "channels": {"NAME": [...]}}`
    Json,
    /// A header `frame,NAME,...` and one row per frame.
    Csv,
}

/// `inbetween eval ...`
#[derive(Args, Debug)]
pub(crate) struct EvalArgs {
    /// The scene file (.inb).
    pub(crate) scene: PathBuf,
    /// Frames: `A-B` (inclusive), `A..B`, a single frame, or a comma list (default: the
    /// scene's `frames` range).
    #[arg(long, value_name = "RANGE", allow_hyphen_values = true)]
    pub(crate) frames: Option<String>,
    /// Channels to print, comma-separated (`ball.tx,slab1.rotateZ`; aliases allowed; each is
    /// printed under the name given). Default: every channel.
    #[arg(long, value_name = "LIST")]
    pub(crate) channels: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = EvalFormat::Json)]
    pub(crate) format: EvalFormat,
}

/// `inbetween check ...`
#[derive(Args, Debug)]
pub(crate) struct CheckArgs {
    /// The scene file (.inb).
    pub(crate) scene: PathBuf,
    /// Print the diagnostics as JSON lines instead of text.
    #[arg(long)]
    pub(crate) json: bool,
}

fn load(path: &Path, json_diags: bool) -> Result<script::Loaded, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = path.display().to_string();
    script::load_with(&name, &text, &FsLoader { base }, &nodes::registry()).map_err(|f| {
        if json_diags {
            for d in &f.diagnostics {
                println!("{}", d.to_json(&f.sources));
            }
        } else {
            eprint!("{}", f.render());
        }
        let n = f.diagnostics.len();
        Failure::input(format!("{name}: {n} error{}", if n == 1 { "" } else { "s" }))
    })
}

pub(crate) fn check(args: CheckArgs, ctx: &Ctx) -> Result<(), Failure> {
    let loaded = load(&args.scene, args.json)?;
    let s = &loaded.scene;
    ctx.info(format!(
        "{}: ok ({} objects, {} channels, {} programs, {} nodes; frames {}..{} at {} fps)",
        args.scene.display(),
        s.objects.len(),
        s.channels.len(),
        s.programs.len(),
        s.nodes.instances.len(),
        s.settings.start,
        s.settings.end,
        s.settings.fps
    ));
    Ok(())
}

/// Parses `A-B`, `A..B`, `A`, or `A,B,C`.
fn parse_frames(spec: &str) -> Result<Vec<f64>, Failure> {
    let bad = || {
        Failure::input(format!(
            "--frames {spec}: expected A-B, A..B, a frame, or a comma list of frames"
        ))
    };
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let mut out = Vec::new();
    for part in spec.split(',') {
        let part = part.trim();
        let range = part.split_once("..").or_else(|| {
            // `A-B` with A possibly negative: split at a `-` that follows a digit.
            let b = part.as_bytes();
            (1..b.len())
                .find(|&i| b[i] == b'-' && b[i - 1].is_ascii_digit())
                .map(|i| (&part[..i], &part[i + 1..]))
        });
        match range {
            Some((a, b)) => {
                let (a, b) = (num(a).ok_or_else(bad)?, num(b).ok_or_else(bad)?);
                if b < a || b - a > 10_000_000.0 {
                    return Err(bad());
                }
                let mut f = a;
                while f <= b {
                    out.push(f);
                    f += 1.0;
                }
            }
            None => out.push(num(part).ok_or_else(bad)?),
        }
    }
    if out.is_empty() {
        return Err(bad());
    }
    Ok(out)
}

pub(crate) fn eval(args: EvalArgs, ctx: &Ctx) -> Result<(), Failure> {
    let loaded = load(&args.scene, false)?;
    let scene = loaded.scene;
    let frames = match &args.frames {
        Some(s) => parse_frames(s)?,
        None => {
            let (a, b) = (scene.settings.start, scene.settings.end);
            parse_frames(&format!("{a}..{b}"))?
        }
    };
    let channels: Vec<(String, ChannelId)> = match &args.channels {
        Some(list) => list
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|name| {
                scene.channel(name).map(|id| (name.to_string(), id)).ok_or_else(|| {
                    Failure::input(format!(
                        "--channels: the scene has no channel `{name}` (channels are object.attr, e.g. ball.tx or ball.translateX)"
                    ))
                })
            })
            .collect::<Result<_, _>>()?,
        None => scene.channels.iter().enumerate().map(|(i, c)| (c.name.clone(), ChannelId::from_index(i))).collect(),
    };
    ctx.debug(format!("{} frames, {} channels", frames.len(), channels.len()));
    let sources = loaded.sources;
    let mut ev = scene::Evaluator::new(scene);
    let values = ev.values_many(&frames).map_err(|e| {
        eprint!("{}", script::render(&[script::eval_diagnostic(&e)], &sources));
        Failure::input(format!("{}: {e}", args.scene.display()))
    })?;
    let mut out = String::new();
    match args.format {
        EvalFormat::Json => {
            out.push_str("{\"frames\": [");
            for (k, f) in frames.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                push_json_num(&mut out, *f);
            }
            out.push_str("], \"channels\": {");
            for (k, (name, id)) in channels.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                out.push_str(&serde_json::to_string(name).unwrap_or_else(|_| "\"?\"".into()));
                out.push_str(": [");
                for (j, row) in values.iter().enumerate() {
                    if j > 0 {
                        out.push_str(", ");
                    }
                    push_json_num(&mut out, row[id.index()]);
                }
                out.push(']');
            }
            out.push_str("}}\n");
        }
        EvalFormat::Csv => {
            out.push_str("frame");
            for (name, _) in &channels {
                out.push(',');
                out.push_str(name);
            }
            out.push('\n');
            for (f, row) in frames.iter().zip(&values) {
                push_f64(&mut out, *f);
                for (_, id) in &channels {
                    out.push(',');
                    push_f64(&mut out, row[id.index()]);
                }
                out.push('\n');
            }
        }
    }
    print(&out)
}

/// A JSON number, shortest round-trip; integers without a fraction; NaN and infinities as
/// `null` (JSON has no such numbers).
fn push_json_num(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str("null");
    } else if v.fract() == 0.0 && v.abs() < 9.0e15 {
        out.push_str(&format!("{}", v as i64));
    } else {
        out.push_str(&serde_json::to_string(&v).unwrap_or_else(|_| "null".into()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_parse_ranges_and_lists() {
        assert_eq!(parse_frames("1-3").unwrap(), vec![1.0, 2.0, 3.0]);
        assert_eq!(parse_frames("-2..0").unwrap(), vec![-2.0, -1.0, 0.0]);
        assert_eq!(parse_frames("5,7.5").unwrap(), vec![5.0, 7.5]);
        assert!(parse_frames("3-1").is_err());
        assert!(parse_frames("x").is_err());
    }

    #[test]
    fn json_numbers_are_lossless() {
        let mut s = String::new();
        push_json_num(&mut s, 0.1 + 0.2);
        assert_eq!(s.parse::<f64>().unwrap(), 0.1 + 0.2);
        let mut s = String::new();
        push_json_num(&mut s, -25.0);
        assert_eq!(s, "-25");
    }
}
