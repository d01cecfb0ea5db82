//! The curve JSON format: the schema of the anchor script `blender_eval.py` (Blender F-Curve
//! fields, Blender names), accepted as is, and extended for what Blender lacks.
//!
//! ```text
//! {
//!   "name": "…",
//!   "extrapolation": "CONSTANT" | "LINEAR",            both sides (Blender)
//!   "auto_smoothing": "NONE" | "CONT_ACCEL",           default CONT_ACCEL (bpy 4.2)
//!   "keys": [{"t", "v", "interpolation", "easing", "back", "amplitude", "period",
//!             "handle_left_type", "handle_right_type", "handle_left": [t, v],
//!             "handle_right": [t, v], "key_type"}, …],
//!   "modifiers": [{"type": "CYCLES" | "STEPPED" | "GENERATOR" | "FNGENERATOR", …}],
//!   "times": [t, …], "sample": {"start", "end", "step"}
//! }
//! ```
//!
//! Extensions (all optional): `"compat": "EXACT" | "BLENDER"`;
//! `"extrapolation_before"` / `"extrapolation_after"`: `"CONSTANT"`, `"LINEAR"`, `"SLOPED"`,
//! `"CYCLE"`, `"CYCLE_OFFSET"`, `"OSCILLATE"`, or an object `{"mode": …, "slope": s,
//! "count": n}`; `"anti_regression": "CONTAIN" | "KEEP_START" | "KEEP_RATIO"`;
//! `"weighted": false` (Maya non-weighted tangents); `"sort_keys": true` (sort keys by time
//! as Blender does, instead of rejecting unsorted input); per key `"v_left"` (dual-valued
//! key), `"tension"`, `"continuity"`, `"bias"` (TCB), the handle types of [`HandleType::name`]
//! and the interpolation `"CONSTANT_NEXT"`.
//!
//! Errors name the field by its JSON path (`keys[3].interpolation`). Numbers are written with
//! the shortest text that reads back to the same `f64` (`serde_json` formats with `ryu`).

use std::fmt;

use geom::DVec2;
use serde_json::{Map, Value, json};

use crate::channel::{
    AntiRegression, AutoSmoothing, Channel, ChannelError, ChannelOptions, Compat, Extrapolation,
};
use crate::easing::{EaseMode, PennerParams};
use crate::key::{HandleType, Interpolation, Key, Tcb};
use crate::modifier::{CycleMode, GeneratorFn, Modifier};

/// Why a curve file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub enum FormatError {
    /// The text is not JSON.
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A field is missing, has the wrong type, or an unknown value.
    Field {
        /// JSON path of the field, e.g. `keys[3].interpolation`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The keys do not form a valid channel.
    Channel(ChannelError),
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FormatError::Syntax { line, column, message } => {
                write!(f, "line {line}, column {column}: {message}")
            }
            FormatError::Field { path, message } => write!(f, "`{path}`: {message}"),
            FormatError::Channel(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for FormatError {}

impl From<ChannelError> for FormatError {
    fn from(e: ChannelError) -> Self {
        FormatError::Channel(e)
    }
}

/// A parsed curve file: the channel and the sample times it asks for.
#[derive(Clone, Debug)]
pub struct CurveFile {
    /// The `"name"` field.
    pub name: String,
    /// The channel (handles recalculated).
    pub channel: Channel,
    /// `"times"` followed by the `"sample"` range (start, start + step, …, end).
    pub times: Vec<f64>,
}

fn err(path: impl Into<String>, message: impl Into<String>) -> FormatError {
    FormatError::Field { path: path.into(), message: message.into() }
}

fn num(v: &Value, path: &str) -> Result<f64, FormatError> {
    v.as_f64().ok_or_else(|| err(path, format!("expected a number, found {}", kind(v))))
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn string<'a>(v: &'a Value, path: &str) -> Result<&'a str, FormatError> {
    v.as_str().ok_or_else(|| err(path, format!("expected a string, found {}", kind(v))))
}

fn boolean(v: &Value, path: &str) -> Result<bool, FormatError> {
    v.as_bool().ok_or_else(|| err(path, format!("expected true or false, found {}", kind(v))))
}

fn count(v: &Value, path: &str) -> Result<u32, FormatError> {
    let x = num(v, path)?;
    if x < 0.0 || x.fract() != 0.0 || x > f64::from(u32::MAX) {
        return Err(err(path, format!("expected a non-negative whole number, found {x}")));
    }
    Ok(x as u32)
}

fn point(v: &Value, path: &str) -> Result<DVec2, FormatError> {
    match v.as_array() {
        Some(a) if a.len() == 2 => {
            Ok(DVec2::new(num(&a[0], &format!("{path}[0]"))?, num(&a[1], &format!("{path}[1]"))?))
        }
        _ => Err(err(path, "expected [frame, value]")),
    }
}

fn one_of<T: Copy>(name: &str, path: &str, options: &[(&str, T)]) -> Result<T, FormatError> {
    options.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        err(path, format!("unknown value \"{name}\" (expected one of {})", names.join(", ")))
    })
}

fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, FormatError> {
    v.as_object().ok_or_else(|| err(path, format!("expected an object, found {}", kind(v))))
}

fn check_fields(obj: &Map<String, Value>, path: &str, allowed: &[&str]) -> Result<(), FormatError> {
    for k in obj.keys() {
        if !allowed.contains(&k.as_str()) {
            let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            return Err(err(p, format!("unknown field (expected one of {})", allowed.join(", "))));
        }
    }
    Ok(())
}

const KEY_FIELDS: &[&str] = &[
    "t",
    "v",
    "interpolation",
    "easing",
    "back",
    "amplitude",
    "period",
    "handle_left_type",
    "handle_right_type",
    "handle_left",
    "handle_right",
    "key_type",
    "v_left",
    "tension",
    "continuity",
    "bias",
];

const KEY_TYPES: &[&str] =
    &["KEYFRAME", "BREAKDOWN", "MOVING_HOLD", "EXTREME", "JITTER", "GENERATED"];

fn parse_key(v: &Value, i: usize) -> Result<Key, FormatError> {
    let path = format!("keys[{i}]");
    let o = object(v, &path)?;
    check_fields(o, &path, KEY_FIELDS)?;
    let f = |name: &str| format!("{path}.{name}");
    let t = num(o.get("t").ok_or_else(|| err(f("t"), "missing (the key's frame)"))?, &f("t"))?;
    let val = num(o.get("v").ok_or_else(|| err(f("v"), "missing (the key's value)"))?, &f("v"))?;
    let mut key = Key::new(t, val);
    if let Some(x) = o.get("interpolation") {
        let s = string(x, &f("interpolation"))?;
        key.interpolation = Interpolation::from_blender_name(s).ok_or_else(|| {
            err(
                f("interpolation"),
                format!(
                    "unknown interpolation \"{s}\" (expected CONSTANT, CONSTANT_NEXT, LINEAR, BEZIER, SINE, QUAD, \
                     CUBIC, QUART, QUINT, EXPO, CIRC, BACK, BOUNCE or ELASTIC)"
                ),
            )
        })?;
    }
    if let Some(x) = o.get("easing") {
        key.easing = one_of(
            string(x, &f("easing"))?,
            &f("easing"),
            &[
                ("AUTO", EaseMode::Auto),
                ("EASE_IN", EaseMode::In),
                ("EASE_OUT", EaseMode::Out),
                ("EASE_IN_OUT", EaseMode::InOut),
            ],
        )?;
    }
    let mut params = PennerParams::DEFAULT;
    for (name, slot) in [
        ("back", &mut params.back),
        ("amplitude", &mut params.amplitude),
        ("period", &mut params.period),
    ] {
        if let Some(x) = o.get(name) {
            *slot = num(x, &f(name))?;
        }
    }
    key.params = params;
    let handle_type = |name: &str| -> Result<Option<HandleType>, FormatError> {
        match o.get(name) {
            None => Ok(None),
            Some(x) => {
                let s = string(x, &f(name))?;
                HandleType::from_name(s).map(Some).ok_or_else(|| {
                    let names: Vec<&str> = HandleType::ALL.iter().map(|h| h.name()).collect();
                    err(
                        f(name),
                        format!(
                            "unknown handle type \"{s}\" (expected one of {})",
                            names.join(", ")
                        ),
                    )
                })
            }
        }
    };
    if let Some(h) = handle_type("handle_left_type")? {
        key.handle_left_type = h;
    }
    if let Some(h) = handle_type("handle_right_type")? {
        key.handle_right_type = h;
    }
    if let Some(x) = o.get("handle_left") {
        key.handle_left = point(x, &f("handle_left"))?;
    }
    if let Some(x) = o.get("handle_right") {
        key.handle_right = point(x, &f("handle_right"))?;
    }
    if let Some(x) = o.get("key_type") {
        let s = string(x, &f("key_type"))?;
        if !KEY_TYPES.contains(&s) {
            return Err(err(
                f("key_type"),
                format!("unknown key type \"{s}\" (expected one of {})", KEY_TYPES.join(", ")),
            ));
        }
    }
    if let Some(x) = o.get("v_left") {
        key.pre_value = Some(num(x, &f("v_left"))?);
    }
    let mut tcb = Tcb::default();
    for (name, slot) in [
        ("tension", &mut tcb.tension),
        ("continuity", &mut tcb.continuity),
        ("bias", &mut tcb.bias),
    ] {
        if let Some(x) = o.get(name) {
            *slot = num(x, &f(name))?;
        }
    }
    key.tcb = tcb;
    Ok(key)
}

fn parse_extrapolation(v: &Value, path: &str) -> Result<Extrapolation, FormatError> {
    let (mode, slope, cnt) = match v {
        Value::String(s) => (s.as_str(), None, 0),
        Value::Object(o) => {
            check_fields(o, path, &["mode", "slope", "count"])?;
            let mode = string(
                o.get("mode").ok_or_else(|| err(format!("{path}.mode"), "missing"))?,
                &format!("{path}.mode"),
            )?;
            let slope = o.get("slope").map(|s| num(s, &format!("{path}.slope"))).transpose()?;
            let cnt = o
                .get("count")
                .map(|c| count(c, &format!("{path}.count")))
                .transpose()?
                .unwrap_or(0);
            (mode, slope, cnt)
        }
        _ => return Err(err(path, format!("expected a string or an object, found {}", kind(v)))),
    };
    Ok(match mode {
        "CONSTANT" => Extrapolation::Constant,
        "LINEAR" => Extrapolation::Linear,
        "SLOPED" => Extrapolation::Sloped(
            slope.ok_or_else(|| err(format!("{path}.slope"), "SLOPED needs a slope"))?,
        ),
        "CYCLE" => Extrapolation::Cycle { count: cnt },
        "CYCLE_OFFSET" => Extrapolation::CycleOffset { count: cnt },
        "OSCILLATE" => Extrapolation::Oscillate { count: cnt },
        other => {
            return Err(err(
                path,
                format!(
                    "unknown extrapolation \"{other}\" (expected CONSTANT, LINEAR, SLOPED, CYCLE, CYCLE_OFFSET or OSCILLATE)"
                ),
            ));
        }
    })
}

const COMMON_MOD_FIELDS: &[&str] = &[
    "type",
    "mute",
    "active",
    "show_expanded",
    "use_restricted_range",
    "use_influence",
    "influence",
    "frame_start",
    "frame_end",
    "blend_in",
    "blend_out",
];

fn parse_modifier(v: &Value, i: usize) -> Result<Option<Modifier>, FormatError> {
    let path = format!("modifiers[{i}]");
    let o = object(v, &path)?;
    let f = |name: &str| format!("{path}.{name}");
    let ty = string(o.get("type").ok_or_else(|| err(f("type"), "missing"))?, &f("type"))?;
    for flag in ["use_restricted_range", "use_influence"] {
        if let Some(x) = o.get(flag)
            && boolean(x, &f(flag))?
        {
            return Err(err(f(flag), "restricted ranges and influence are not supported"));
        }
    }
    let muted = o.get("mute").map(|x| boolean(x, &f("mute"))).transpose()?.unwrap_or(false);
    let getn = |name: &str, default: f64| {
        o.get(name).map(|x| num(x, &f(name))).transpose().map(|x| x.unwrap_or(default))
    };
    let getb = |name: &str| {
        o.get(name).map(|x| boolean(x, &f(name))).transpose().map(|x| x.unwrap_or(false))
    };
    let allow = |extra: &[&str]| {
        let mut all: Vec<&str> = COMMON_MOD_FIELDS.to_vec();
        all.extend_from_slice(extra);
        check_fields(o, &path, &all)
    };
    let m = match ty {
        "CYCLES" => {
            allow(&["mode_before", "mode_after", "cycles_before", "cycles_after"])?;
            let mode = |name: &str| -> Result<CycleMode, FormatError> {
                match o.get(name) {
                    None => Ok(CycleMode::Repeat),
                    Some(x) => {
                        let s = string(x, &f(name))?;
                        CycleMode::from_blender_name(s).ok_or_else(|| {
                            err(f(name), format!("unknown cycle mode \"{s}\" (expected NONE, REPEAT, REPEAT_OFFSET or MIRROR)"))
                        })
                    }
                }
            };
            let cnt = |name: &str| {
                o.get(name).map(|x| count(x, &f(name))).transpose().map(|x| x.unwrap_or(0))
            };
            Modifier::Cycles {
                before: mode("mode_before")?,
                after: mode("mode_after")?,
                count_before: cnt("cycles_before")?,
                count_after: cnt("cycles_after")?,
            }
        }
        "STEPPED" => {
            allow(&["frame_step", "frame_offset", "use_frame_start", "use_frame_end"])?;
            let start =
                if getb("use_frame_start")? { Some(getn("frame_start", 1.0)?) } else { None };
            let end = if getb("use_frame_end")? { Some(getn("frame_end", 1.0)?) } else { None };
            Modifier::Stepped {
                step: getn("frame_step", 2.0)?,
                offset: getn("frame_offset", 0.0)?,
                start,
                end,
            }
        }
        "GENERATOR" => {
            allow(&["mode", "poly_order", "coefficients", "use_additive"])?;
            let factorised = match o.get("mode") {
                None => false,
                Some(x) => one_of(
                    string(x, &f("mode"))?,
                    &f("mode"),
                    &[("POLYNOMIAL", false), ("POLYNOMIAL_FACTORISED", true)],
                )?,
            };
            let order = o
                .get("poly_order")
                .map(|x| count(x, &f("poly_order")))
                .transpose()?
                .unwrap_or(1)
                .max(1) as usize;
            let len = if factorised { 2 * order } else { order + 1 };
            let mut coefficients = vec![0.0; len];
            if factorised {
                for pair in coefficients.chunks_exact_mut(2) {
                    pair[0] = 1.0;
                }
            } else {
                coefficients[1] = 1.0;
            }
            if let Some(x) = o.get("coefficients") {
                let a = x
                    .as_array()
                    .ok_or_else(|| err(f("coefficients"), "expected an array of numbers"))?;
                if a.len() > len {
                    return Err(err(
                        f("coefficients"),
                        format!("{} coefficients for poly_order {order} (at most {len})", a.len()),
                    ));
                }
                for (j, c) in a.iter().enumerate() {
                    coefficients[j] = num(c, &format!("{path}.coefficients[{j}]"))?;
                }
            }
            Modifier::Generator { coefficients, factorised, additive: getb("use_additive")? }
        }
        "FNGENERATOR" => {
            allow(&[
                "function_type",
                "amplitude",
                "phase_multiplier",
                "phase_offset",
                "value_offset",
                "use_additive",
            ])?;
            let function = match o.get("function_type") {
                None => GeneratorFn::Sin,
                Some(x) => {
                    let s = string(x, &f("function_type"))?;
                    GeneratorFn::from_blender_name(s).ok_or_else(|| {
                        err(f("function_type"), format!("unknown function \"{s}\" (expected SIN, COS, TAN, SQRT, LN or SINC)"))
                    })?
                }
            };
            Modifier::FnGenerator {
                function,
                amplitude: getn("amplitude", 1.0)?,
                phase_multiplier: getn("phase_multiplier", 1.0)?,
                phase_offset: getn("phase_offset", 0.0)?,
                value_offset: getn("value_offset", 0.0)?,
                additive: getb("use_additive")?,
            }
        }
        "NOISE" | "LIMITS" | "ENVELOPE" => {
            return Err(err(
                f("type"),
                format!(
                    "the {ty} modifier is not supported (CYCLES, STEPPED, GENERATOR, FNGENERATOR are)"
                ),
            ));
        }
        other => {
            return Err(err(
                f("type"),
                format!(
                    "unknown modifier \"{other}\" (expected CYCLES, STEPPED, GENERATOR or FNGENERATOR)"
                ),
            ));
        }
    };
    Ok(if muted { None } else { Some(m) })
}

const TOP_FIELDS: &[&str] = &[
    "name",
    "extrapolation",
    "auto_smoothing",
    "keys",
    "modifiers",
    "times",
    "sample",
    "compat",
    "extrapolation_before",
    "extrapolation_after",
    "anti_regression",
    "weighted",
    "sort_keys",
];

/// Parses a curve file (see the module docs).
pub fn parse_curve(text: &str) -> Result<CurveFile, FormatError> {
    let v: Value = serde_json::from_str(text).map_err(|e| FormatError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    parse_curve_value(&v)
}

/// [`parse_curve`] from an already parsed JSON value.
pub fn parse_curve_value(v: &Value) -> Result<CurveFile, FormatError> {
    let o = object(v, "(top level)")?;
    check_fields(o, "", TOP_FIELDS)?;
    let name = match o.get("name") {
        Some(x) => string(x, "name")?.to_string(),
        None => String::new(),
    };
    let mut opts = ChannelOptions::DEFAULT;
    if let Some(x) = o.get("extrapolation") {
        let e = one_of(
            string(x, "extrapolation")?,
            "extrapolation",
            &[("CONSTANT", Extrapolation::Constant), ("LINEAR", Extrapolation::Linear)],
        )?;
        opts = opts.with_extrapolation(e);
    }
    if let Some(x) = o.get("extrapolation_before") {
        opts.pre = parse_extrapolation(x, "extrapolation_before")?;
    }
    if let Some(x) = o.get("extrapolation_after") {
        opts.post = parse_extrapolation(x, "extrapolation_after")?;
    }
    if let Some(x) = o.get("auto_smoothing") {
        opts.auto_smoothing = one_of(
            string(x, "auto_smoothing")?,
            "auto_smoothing",
            &[("NONE", AutoSmoothing::None), ("CONT_ACCEL", AutoSmoothing::ContAccel)],
        )?;
    }
    if let Some(x) = o.get("anti_regression") {
        opts.anti_regression = one_of(
            string(x, "anti_regression")?,
            "anti_regression",
            &[
                ("CONTAIN", AntiRegression::Contain),
                ("KEEP_START", AntiRegression::KeepStart),
                ("KEEP_RATIO", AntiRegression::KeepRatio),
            ],
        )?;
    }
    if let Some(x) = o.get("weighted") {
        opts.weighted = boolean(x, "weighted")?;
    }
    if let Some(x) = o.get("compat") {
        opts.compat = one_of(
            string(x, "compat")?,
            "compat",
            &[
                ("EXACT", Compat::Exact),
                ("BLENDER", Compat::Blender),
                ("blender", Compat::Blender),
                ("exact", Compat::Exact),
            ],
        )?;
    }
    if let Some(x) = o.get("modifiers") {
        let a = x.as_array().ok_or_else(|| err("modifiers", "expected an array"))?;
        for (i, m) in a.iter().enumerate() {
            if let Some(m) = parse_modifier(m, i)? {
                opts.modifiers.push(m);
            }
        }
    }
    let keys_v = o.get("keys").ok_or_else(|| err("keys", "missing (the list of keys)"))?;
    let keys_a = keys_v
        .as_array()
        .ok_or_else(|| err("keys", format!("expected an array, found {}", kind(keys_v))))?;
    let mut keys =
        keys_a.iter().enumerate().map(|(i, k)| parse_key(k, i)).collect::<Result<Vec<_>, _>>()?;
    let sort = o.get("sort_keys").map(|x| boolean(x, "sort_keys")).transpose()?.unwrap_or(false);
    if sort {
        keys.sort_by(|a, b| a.time.total_cmp(&b.time));
    }
    let mut times = Vec::new();
    if let Some(x) = o.get("times") {
        let a = x.as_array().ok_or_else(|| err("times", "expected an array of frames"))?;
        for (i, t) in a.iter().enumerate() {
            times.push(num(t, &format!("times[{i}]"))?);
        }
    }
    if let Some(x) = o.get("sample") {
        let so = object(x, "sample")?;
        check_fields(so, "sample", &["start", "end", "step"])?;
        let g = |n: &str| {
            num(
                so.get(n).ok_or_else(|| err(format!("sample.{n}"), "missing"))?,
                &format!("sample.{n}"),
            )
        };
        times.extend(
            sample_range(g("start")?, g("end")?, g("step")?).map_err(|m| err("sample", m))?,
        );
    }
    let channel = Channel::new(keys, opts)?;
    Ok(CurveFile { name, channel, times })
}

/// The frames `start, start + step, …` up to `end` inclusive, as `blender_eval.py` makes them:
/// `round(start + i·step, 10)` for `i = 0 … round((end − start)/step)`. At most 10,000,000
/// samples.
pub fn sample_range(start: f64, end: f64, step: f64) -> Result<Vec<f64>, String> {
    if !(start.is_finite() && end.is_finite() && step.is_finite()) {
        return Err("start, end and step must be finite".into());
    }
    if step <= 0.0 {
        return Err(format!("step must be positive, got {step}"));
    }
    if end < start {
        return Err(format!("end ({end}) is before start ({start})"));
    }
    let n = ((end - start) / step).round();
    if n > 1e7 {
        return Err(format!("{n} samples is too many (at most 10,000,000)"));
    }
    Ok((0..=n as u64).map(|i| round10(start + i as f64 * step)).collect())
}

fn round10(x: f64) -> f64 {
    let r = (x * 1e10).round() / 1e10;
    if r.is_finite() { r } else { x }
}

/// The keys as `blender_eval.py` prints them after handle recalculation (`co`, handles,
/// types, interpolation, easing, back, amplitude, period), plus `v_left` for dual keys.
pub fn keys_json(ch: &Channel) -> Value {
    Value::Array(
        ch.keys()
            .iter()
            .map(|k| {
                let mut o = json!({
                    "co": [k.time, k.value],
                    "handle_left": [k.handle_left.x, k.handle_left.y],
                    "handle_right": [k.handle_right.x, k.handle_right.y],
                    "handle_left_type": k.handle_left_type.name(),
                    "handle_right_type": k.handle_right_type.name(),
                    "interpolation": k.interpolation.blender_name(),
                    "easing": k.easing.blender_name(),
                    "back": k.params.back,
                    "amplitude": k.params.amplitude,
                    "period": k.params.period,
                });
                if let Some(p) = k.pre_value {
                    o["v_left"] = json!(p);
                }
                o
            })
            .collect(),
    )
}

/// `{"samples": [[t, v], …], "keys": [...]}`, the output of `inbetween curve eval`.
pub fn eval_json(ch: &Channel, times: &[f64]) -> Value {
    let mut c = ch.cursor();
    let samples: Vec<Value> = times.iter().map(|&t| json!([t, c.eval(t)])).collect();
    json!({ "samples": samples, "keys": keys_json(ch) })
}

/// The channel as a curve file that [`parse_curve`] reads back to the same channel (every
/// handle written as FREE-equivalent data with its type, so recalculation reproduces it).
pub fn channel_json(ch: &Channel, name: &str) -> Value {
    let o = ch.options();
    let ex = |e: Extrapolation| match e {
        Extrapolation::Constant => json!("CONSTANT"),
        Extrapolation::Linear => json!("LINEAR"),
        Extrapolation::Sloped(s) => json!({"mode": "SLOPED", "slope": s}),
        Extrapolation::Cycle { count } => json!({"mode": "CYCLE", "count": count}),
        Extrapolation::CycleOffset { count } => json!({"mode": "CYCLE_OFFSET", "count": count}),
        Extrapolation::Oscillate { count } => json!({"mode": "OSCILLATE", "count": count}),
    };
    let keys: Vec<Value> = ch
        .keys()
        .iter()
        .map(|k| {
            let mut v = json!({
                "t": k.time, "v": k.value,
                "interpolation": k.interpolation.blender_name(),
                "easing": k.easing.blender_name(),
                "back": k.params.back, "amplitude": k.params.amplitude, "period": k.params.period,
                "handle_left_type": k.handle_left_type.name(),
                "handle_right_type": k.handle_right_type.name(),
                "handle_left": [k.handle_left.x, k.handle_left.y],
                "handle_right": [k.handle_right.x, k.handle_right.y],
            });
            if let Some(p) = k.pre_value {
                v["v_left"] = json!(p);
            }
            if k.tcb != Tcb::default() {
                v["tension"] = json!(k.tcb.tension);
                v["continuity"] = json!(k.tcb.continuity);
                v["bias"] = json!(k.tcb.bias);
            }
            v
        })
        .collect();
    let mods: Vec<Value> = o
        .modifiers
        .iter()
        .map(|m| match m {
            Modifier::Cycles { before, after, count_before, count_after } => json!({
                "type": "CYCLES", "mode_before": before.blender_name(), "mode_after": after.blender_name(),
                "cycles_before": count_before, "cycles_after": count_after}),
            Modifier::Stepped { step, offset, start, end } => {
                let mut v = json!({"type": "STEPPED", "frame_step": step, "frame_offset": offset});
                if let Some(s) = start {
                    v["use_frame_start"] = json!(true);
                    v["frame_start"] = json!(s);
                }
                if let Some(e) = end {
                    v["use_frame_end"] = json!(true);
                    v["frame_end"] = json!(e);
                }
                v
            }
            Modifier::Generator { coefficients, factorised, additive } => {
                let order = if *factorised { coefficients.len() / 2 } else { coefficients.len().saturating_sub(1) };
                json!({"type": "GENERATOR", "mode": if *factorised { "POLYNOMIAL_FACTORISED" } else { "POLYNOMIAL" },
                       "poly_order": order.max(1), "coefficients": coefficients, "use_additive": additive})
            }
            Modifier::FnGenerator { function, amplitude, phase_multiplier, phase_offset, value_offset, additive } => json!({
                "type": "FNGENERATOR", "function_type": function.blender_name(), "amplitude": amplitude,
                "phase_multiplier": phase_multiplier, "phase_offset": phase_offset, "value_offset": value_offset,
                "use_additive": additive}),
        })
        .collect();
    json!({
        "name": name,
        "extrapolation_before": ex(o.pre),
        "extrapolation_after": ex(o.post),
        "auto_smoothing": match o.auto_smoothing { AutoSmoothing::None => "NONE", AutoSmoothing::ContAccel => "CONT_ACCEL" },
        "anti_regression": match o.anti_regression {
            AntiRegression::Contain => "CONTAIN", AntiRegression::KeepStart => "KEEP_START", AntiRegression::KeepRatio => "KEEP_RATIO" },
        "weighted": o.weighted,
        "compat": match o.compat { Compat::Exact => "EXACT", Compat::Blender => "BLENDER" },
        "keys": keys,
        "modifiers": mods,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_err(text: &str) -> String {
        match parse_curve(text) {
            Err(FormatError::Field { path, .. }) => path,
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_key_index_and_field() {
        assert_eq!(
            field_err(
                r#"{"keys": [{"t": 1, "v": 0}, {"t": 2, "v": 1, "interpolation": "BEZIERR"}]}"#
            ),
            "keys[1].interpolation"
        );
        assert_eq!(
            field_err(r#"{"keys": [{"t": 1, "v": 0, "handle_left_type": "AUTOO"}]}"#),
            "keys[0].handle_left_type"
        );
        assert_eq!(field_err(r#"{"keys": [{"t": 1}]}"#), "keys[0].v");
        assert_eq!(field_err(r#"{"keys": [{"t": "x", "v": 0}]}"#), "keys[0].t");
        assert_eq!(field_err(r#"{"keys": [{"t": 1, "v": 0, "tangent": 3}]}"#), "keys[0].tangent");
        assert_eq!(
            field_err(r#"{"keys": [{"t": 1, "v": 0}], "modifiers": [{"type": "NOISE"}]}"#),
            "modifiers[0].type"
        );
        assert_eq!(
            field_err(r#"{"keys": [{"t": 1, "v": 0}], "extrapolation": "CYCLIC"}"#),
            "extrapolation"
        );
        match parse_curve(r#"{"keys": [{"t": 2, "v": 0}, {"t": 1, "v": 1}]}"#) {
            Err(FormatError::Channel(ChannelError::KeysNotSorted { index: 1 })) => {}
            other => panic!("{other:?}"),
        }
        match parse_curve(r#"{"keys": [{"t": 1, "v": 0}, {"t": 1, "v": 1}]}"#) {
            Err(FormatError::Channel(ChannelError::DuplicateTime { index: 1, .. })) => {}
            other => panic!("{other:?}"),
        }
        // Blender: a curve without keys evaluates to 0.
        assert_eq!(parse_curve(r#"{"keys": []}"#).unwrap().channel.eval(3.0), 0.0);
        match parse_curve(r#"{"keys": [{"t": 1, "v": 0}], "modifiers": [{"type": "CYCLES"}]}"#) {
            Err(FormatError::Channel(ChannelError::TooFewKeys { needed: 2, got: 1, .. })) => {}
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            parse_curve("{\"keys\": [1e999]}"),
            Err(FormatError::Syntax { .. }) | Err(FormatError::Field { .. })
        ));
        let sorted =
            parse_curve(r#"{"sort_keys": true, "keys": [{"t": 2, "v": 0}, {"t": 1, "v": 1}]}"#)
                .unwrap();
        assert_eq!(sorted.channel.keys()[0].time, 1.0);
    }

    #[test]
    fn numbers_round_trip_bitwise() {
        // Issue 12: shortest round-trip text, read back bitwise equal.
        let vals = [
            0.1,
            1.0 / 3.0,
            2.0f64.sqrt() * 1e-300,
            123_456_789.123_456_78,
            -7.3e15,
            f64::MIN_POSITIVE,
            5e-324,
        ];
        let text = serde_json::to_string(&json!(vals)).unwrap();
        let back: Vec<f64> = serde_json::from_str(&text).unwrap();
        for (a, b) in vals.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{text}");
        }
        assert!(text.contains("0.1,"), "{text}");
    }

    #[test]
    fn channel_json_round_trips() {
        let text = r#"{"extrapolation_before": {"mode": "CYCLE_OFFSET", "count": 2}, "extrapolation_after": {"mode": "SLOPED", "slope": 0.5},
            "keys": [{"t": 0, "v": 0.1}, {"t": 3.3, "v": 2, "v_left": 1, "interpolation": "ELASTIC", "easing": "EASE_IN"},
                     {"t": 7, "v": -1, "handle_left_type": "TCB", "handle_right_type": "TCB", "tension": 0.5}, {"t": 9, "v": 0}],
            "modifiers": [{"type": "STEPPED", "frame_step": 1.5}, {"type": "GENERATOR", "coefficients": [1, 2], "use_additive": true}]}"#;
        let a = parse_curve(text).unwrap().channel;
        let b = parse_curve(&channel_json(&a, "x").to_string()).unwrap().channel;
        assert_eq!(a.keys(), b.keys());
        assert_eq!(a.options(), b.options());
        for i in -40..200 {
            let t = f64::from(i) * 0.1;
            assert_eq!(a.eval(t).to_bits(), b.eval(t).to_bits());
        }
    }
}
