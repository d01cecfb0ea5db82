//! `inbetween curve eval|plot`: key-frame curves in the Blender-compatible curve JSON
//! (`inbetween_curves::format`).

use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use curves::format::{self, CurveFile};
use curves::plot::{PlotOptions, plot_raster, plot_svg};
use curves::{Channel, Compat};
use serde_json::Value;

use crate::output::print;
use crate::{Ctx, Failure};

/// Numeric contract of `curve eval`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum CompatArg {
    /// f64 throughout (the exact curve).
    Exact,
    /// Blender 4.2's float32 behaviour (what a Blender user sees).
    Blender,
}

/// `inbetween curve ...`
#[derive(Subcommand, Debug)]
pub(crate) enum CurveCommand {
    /// Evaluate a curve: prints {"samples": [[t, v], ...], "keys": [...]} as JSON, the keys
    /// after handle recalculation. Without --at/--sample the file's "times"/"sample" are used.
    #[command(after_help = "Examples:\n  inbetween curve eval walk.json --at 1,2.5,10\n  \
        inbetween curve eval walk.json --sample 0:48:0.5 --compat blender")]
    Eval {
        /// A curve JSON file (the schema of `blender_eval.py`, see the curves crate docs), or a
        /// .gltf/.glb file: every animation channel is evaluated (times in seconds) and printed
        /// as {"channels": [{"name", "path", "samples": [[t, [v, ...]], ...]}]}.
        file: PathBuf,
        /// Frames to evaluate, comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_name = "T1,T2,..")]
        at: Vec<f64>,
        /// An inclusive range of frames START:END:STEP.
        #[arg(long, allow_hyphen_values = true, value_name = "START:END:STEP")]
        sample: Option<String>,
        /// Exact f64 evaluation, or Blender's float32 behaviour (overrides the file's "compat").
        #[arg(long, value_enum)]
        compat: Option<CompatArg>,
        /// Also print the derivative (value per frame) at each time: [t, v, dv/dt].
        #[arg(long)]
        deriv: bool,
    },
    /// Draw a curve with its keys and handles as SVG or PNG.
    #[command(after_help = "Example:\n  inbetween curve plot walk.json -o walk.svg --range 0:100")]
    Plot {
        /// A curve JSON file.
        file: PathBuf,
        /// The output: .svg or .png.
        #[arg(short, long)]
        output: PathBuf,
        /// Width in pixels.
        #[arg(long, default_value_t = 800)]
        width: u32,
        /// Height in pixels.
        #[arg(long, default_value_t = 400)]
        height: u32,
        /// Frames to show START:END (default: the keys' range plus 10 %).
        #[arg(long, allow_hyphen_values = true, value_name = "START:END")]
        range: Option<String>,
    },
}

pub(crate) fn run(cmd: CurveCommand, ctx: &Ctx) -> Result<(), Failure> {
    match cmd {
        CurveCommand::Eval { file, at, sample, compat, deriv } => {
            if is_gltf(&file) {
                return eval_gltf(&file, &at, sample.as_deref(), ctx);
            }
            let mut curve = read(
                &file,
                compat.map(|c| match c {
                    CompatArg::Exact => Compat::Exact,
                    CompatArg::Blender => Compat::Blender,
                }),
            )?;
            let mut times = Vec::new();
            for (i, t) in at.iter().enumerate() {
                if !t.is_finite() {
                    return Err(Failure::input(format!(
                        "--at: value {} ({t}) is not a finite frame",
                        i + 1
                    )));
                }
            }
            times.extend(at);
            if let Some(s) = &sample {
                times.extend(parse_sample(s)?);
            }
            if times.is_empty() {
                times = std::mem::take(&mut curve.times);
            }
            ctx.debug(format!(
                "{}: {} keys, {} times",
                file.display(),
                curve.channel.keys().len(),
                times.len()
            ));
            print(&eval_text(&curve.channel, &times, deriv))
        }
        CurveCommand::Plot { file, output, width, height, range } => {
            let ext =
                output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            if ext != "svg" && ext != "png" {
                return Err(Failure::input(format!(
                    "{}: the plot must be .svg or .png",
                    output.display()
                )));
            }
            if width < 16 || height < 16 || width > 16384 || height > 16384 {
                return Err(Failure::input(format!(
                    "--width/--height: {width}×{height} is outside 16…16384 pixels"
                )));
            }
            let curve = read(&file, None)?;
            let mut opts = PlotOptions::DEFAULT.with_size(width, height);
            if let Some(r) = &range {
                let (a, b) = parse_range(r)?;
                opts = opts.with_range(a, b);
            }
            if ext == "svg" {
                inbetween_io::write_atomic_bytes(
                    &output,
                    plot_svg(&curve.channel, &opts).as_bytes(),
                )?;
            } else {
                inbetween_io::image::write(&output, &plot_raster(&curve.channel, &opts))?;
            }
            ctx.info(format!("wrote {}", output.display()));
            Ok(())
        }
    }
}

fn is_gltf(file: &Path) -> bool {
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    ext == "glb" || ext == "gltf"
}

/// `curve eval FILE.glb`: every channel of the file at the given times (seconds); without
/// times, at the union of all channels' key times.
fn eval_gltf(file: &Path, at: &[f64], sample: Option<&str>, ctx: &Ctx) -> Result<(), Failure> {
    let channels = curves::read_gltf_channels(file)
        .map_err(|e| Failure::input(format!("{}: {e}", file.display())))?;
    let mut times: Vec<f64> = at.to_vec();
    for (i, t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(Failure::input(format!(
                "--at: value {} ({t}) is not a finite time",
                i + 1
            )));
        }
    }
    if let Some(s) = sample {
        times.extend(parse_sample(s)?);
    }
    if times.is_empty() {
        times = channels.iter().flat_map(|c| c.sampler.inputs().iter().copied()).collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
    }
    ctx.debug(format!("{}: {} channels, {} times", file.display(), channels.len(), times.len()));
    let values = curves::evaluate_channels(&channels, &times);
    let j = |v: &Value| serde_json::to_string(v).unwrap_or_else(|_| "null".into());
    let mut out = String::from("{\n \"channels\": [");
    for (ci, c) in values.iter().enumerate() {
        out.push_str(if ci == 0 { "\n  {" } else { ",\n  {" });
        out.push_str(&format!(
            "\"name\": {}, \"path\": {}, \"samples\": [",
            j(&Value::from(c.name.clone())),
            j(&Value::from(c.path.name()))
        ));
        for (i, (t, v)) in times.iter().zip(&c.values).enumerate() {
            out.push_str(if i == 0 { "\n   " } else { ",\n   " });
            out.push_str(&j(&serde_json::json!([t, v])));
        }
        out.push_str("]}");
    }
    out.push_str(if values.is_empty() { "]\n}\n" } else { "\n ]\n}\n" });
    print(&out)
}

fn read(file: &Path, compat: Option<Compat>) -> Result<CurveFile, Failure> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| Failure::input(format!("{}: {e}", file.display())))?;
    let mut v: Value = serde_json::from_str(&text).map_err(|e| {
        Failure::input(format!(
            "{}: line {}, column {}: not a curve JSON file: {e}",
            file.display(),
            e.line(),
            e.column()
        ))
    })?;
    if let Some(c) = compat
        && let Some(o) = v.as_object_mut()
    {
        o.insert(
            "compat".into(),
            Value::from(if c == Compat::Blender { "BLENDER" } else { "EXACT" }),
        );
    }
    format::parse_curve_value(&v).map_err(|e| Failure::input(format!("{}: {e}", file.display())))
}

fn parse_sample(s: &str) -> Result<Vec<f64>, Failure> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || Failure::input(format!("--sample: expected START:END:STEP, got \"{s}\""));
    if parts.len() != 3 {
        return Err(bad());
    }
    let n: Vec<f64> = parts
        .iter()
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    format::sample_range(n[0], n[1], n[2]).map_err(|m| Failure::input(format!("--sample: {m}")))
}

fn parse_range(s: &str) -> Result<(f64, f64), Failure> {
    let bad =
        || Failure::input(format!("--range: expected START:END with START < END, got \"{s}\""));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b) =
        (a.trim().parse::<f64>().map_err(|_| bad())?, b.trim().parse::<f64>().map_err(|_| bad())?);
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

/// The output JSON, one sample and one key per line; numbers in shortest round-trip form.
fn eval_text(ch: &Channel, times: &[f64], deriv: bool) -> String {
    let j = |v: &Value| serde_json::to_string(v).unwrap_or_else(|_| "null".into());
    let mut out = String::from("{\n \"samples\": [");
    for (i, &t) in times.iter().enumerate() {
        let s = if deriv {
            let (v, d) = ch.eval_with_deriv(t);
            serde_json::json!([t, v, d])
        } else {
            serde_json::json!([t, ch.eval(t)])
        };
        out.push_str(if i == 0 { "\n  " } else { ",\n  " });
        out.push_str(&j(&s));
    }
    out.push_str(if times.is_empty() { "],\n \"keys\": [" } else { "\n ],\n \"keys\": [" });
    let keys = format::keys_json(ch);
    let keys = keys.as_array().map(Vec::as_slice).unwrap_or(&[]);
    for (i, k) in keys.iter().enumerate() {
        out.push_str(if i == 0 { "\n  " } else { ",\n  " });
        out.push_str(&j(k));
    }
    out.push_str(if keys.is_empty() { "]\n}\n" } else { "\n ]\n}\n" });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_text_is_json_with_lossless_numbers() {
        let curve = format::parse_curve(
            r#"{"keys": [{"t": 0, "v": 0.1, "interpolation": "LINEAR"}, {"t": 3, "v": 1}]}"#,
        )
        .unwrap();
        let text = eval_text(&curve.channel, &[0.0, 1.0, 1.0 / 3.0], true);
        let v: Value = serde_json::from_str(&text).unwrap();
        let s = v["samples"].as_array().unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s[2][0].as_f64().unwrap().to_bits(), (1.0f64 / 3.0).to_bits());
        assert_eq!(s[1][1].as_f64().unwrap().to_bits(), curve.channel.eval(1.0).to_bits());
        assert_eq!(v["keys"].as_array().unwrap().len(), 2);
        assert!(parse_sample("0:1").is_err());
        assert_eq!(parse_sample("-1:1:0.5").unwrap(), vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert!(parse_range("3:1").is_err());
    }
}
