//! Blender's F-Curve modifiers that the channel evaluates: Cycles, Stepped, Generator and
//! `FnGenerator` (Blender 4.2 `fmodifier.cc`).

/// How a Cycles modifier (or a cyclic [`crate::Extrapolation`]) repeats the keyed range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CycleMode {
    /// No repetition on this side.
    None,
    /// Exact copies (USD `LoopReset`, Maya cycle).
    #[default]
    Repeat,
    /// Copies offset by the value change over the range, so the ends meet (USD
    /// `LoopRepeat`, Maya cycle-with-offset).
    RepeatOffset,
    /// Alternately forward and backward (Maya/USD oscillate).
    Mirror,
}

impl CycleMode {
    /// The Blender name (`"NONE"`, `"REPEAT"`, `"REPEAT_OFFSET"`, `"MIRROR"`).
    pub fn blender_name(self) -> &'static str {
        match self {
            CycleMode::None => "NONE",
            CycleMode::Repeat => "REPEAT",
            CycleMode::RepeatOffset => "REPEAT_OFFSET",
            CycleMode::Mirror => "MIRROR",
        }
    }

    /// Parses [`CycleMode::blender_name`].
    pub fn from_blender_name(name: &str) -> Option<CycleMode> {
        [CycleMode::None, CycleMode::Repeat, CycleMode::RepeatOffset, CycleMode::Mirror]
            .into_iter()
            .find(|m| m.blender_name() == name)
    }
}

/// The built-in function of an [`Modifier::FnGenerator`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GeneratorFn {
    /// `sin`.
    #[default]
    Sin,
    /// `cos`.
    Cos,
    /// `tan`.
    Tan,
    /// `sqrt`; Blender gives no value (0, or nothing added) for arguments ≤ 0.
    Sqrt,
    /// Natural log; Blender gives no value for arguments ≤ 0.
    Ln,
    /// The normalised sinc `sin(πx)/(πx)` (Blender's; 1 for `|x| < 1e-4`).
    Sinc,
}

impl GeneratorFn {
    /// The Blender name (`"SIN"`, `"COS"`, `"TAN"`, `"SQRT"`, `"LN"`, `"SINC"`).
    pub fn blender_name(self) -> &'static str {
        match self {
            GeneratorFn::Sin => "SIN",
            GeneratorFn::Cos => "COS",
            GeneratorFn::Tan => "TAN",
            GeneratorFn::Sqrt => "SQRT",
            GeneratorFn::Ln => "LN",
            GeneratorFn::Sinc => "SINC",
        }
    }

    /// Parses [`GeneratorFn::blender_name`].
    pub fn from_blender_name(name: &str) -> Option<GeneratorFn> {
        [
            GeneratorFn::Sin,
            GeneratorFn::Cos,
            GeneratorFn::Tan,
            GeneratorFn::Sqrt,
            GeneratorFn::Ln,
            GeneratorFn::Sinc,
        ]
        .into_iter()
        .find(|m| m.blender_name() == name)
    }

    /// `(f(x), f′(x))`, or `None` where Blender defines no value.
    pub(crate) fn eval(self, x: f64) -> Option<(f64, f64)> {
        match self {
            GeneratorFn::Sin => Some((x.sin(), x.cos())),
            GeneratorFn::Cos => Some((x.cos(), -x.sin())),
            GeneratorFn::Tan => {
                let t = x.tan();
                Some((t, 1.0 + t * t))
            }
            GeneratorFn::Sqrt => (x > 0.0).then(|| {
                let r = x.sqrt();
                (r, 0.5 / r)
            }),
            GeneratorFn::Ln => (x > 0.0).then(|| (x.ln(), 1.0 / x)),
            GeneratorFn::Sinc => Some(if x.abs() < 1e-4 {
                (1.0, 0.0)
            } else {
                let px = std::f64::consts::PI * x;
                (px.sin() / px, (px * px.cos() - px.sin()) / (px * x))
            }),
        }
    }
}

/// A Blender F-Curve modifier.
///
/// Time modifiers (Cycles, Stepped) run from the last to the first; value modifiers
/// (Cycles' offset, Generator, `FnGenerator`) from the first to the last and see the remapped
/// time. As in Blender, **Cycles only works as the first modifier** (elsewhere it does
/// nothing).
#[derive(Clone, Debug, PartialEq)]
pub enum Modifier {
    /// Repeat the keyed range before and after it.
    Cycles {
        /// Mode before the first key.
        before: CycleMode,
        /// Mode after the last key.
        after: CycleMode,
        /// Repetitions before (0 = infinite). Beyond them the plain extrapolation applies.
        count_before: u32,
        /// Repetitions after (0 = infinite).
        count_after: u32,
    },
    /// Hold the value for `step` frames: `t′ = trunc((t − offset)/step)·step + offset`
    /// (truncation toward zero, as Blender, so it is asymmetric before `offset`).
    Stepped {
        /// Frames per step (> 0).
        step: f64,
        /// Phase of the steps.
        offset: f64,
        /// Only frames at or after this one are stepped.
        start: Option<f64>,
        /// Only frames at or before this one are stepped.
        end: Option<f64>,
    },
    /// A polynomial of the (remapped) frame.
    Generator {
        /// Coefficients. Expanded form: `Σ c_i·t^i`. Factorised form: pairs `(a, b)` giving
        /// `Π (a·t + b)`.
        coefficients: Vec<f64>,
        /// Factorised (Blender `POLYNOMIAL_FACTORISED`) instead of expanded.
        factorised: bool,
        /// Add to the keyed value instead of replacing it.
        additive: bool,
    },
    /// `amplitude·f(phase_multiplier·t + phase_offset) + value_offset`.
    FnGenerator {
        /// The function.
        function: GeneratorFn,
        /// Scale of the function's value.
        amplitude: f64,
        /// Scale of the frame.
        phase_multiplier: f64,
        /// Added to the scaled frame.
        phase_offset: f64,
        /// Added to the result.
        value_offset: f64,
        /// Add to the keyed value instead of replacing it.
        additive: bool,
    },
}

impl Modifier {
    /// A Cycles modifier repeating both sides forever.
    pub const CYCLES: Modifier = Modifier::Cycles {
        before: CycleMode::Repeat,
        after: CycleMode::Repeat,
        count_before: 0,
        count_after: 0,
    };

    /// The Blender type name (`"CYCLES"`, `"STEPPED"`, `"GENERATOR"`, `"FNGENERATOR"`).
    pub fn blender_name(&self) -> &'static str {
        match self {
            Modifier::Cycles { .. } => "CYCLES",
            Modifier::Stepped { .. } => "STEPPED",
            Modifier::Generator { .. } => "GENERATOR",
            Modifier::FnGenerator { .. } => "FNGENERATOR",
        }
    }

    /// Checks the numbers; `Err((field, reason))`.
    pub(crate) fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        let fin = |f: &'static str, v: f64| {
            if v.is_finite() { Ok(()) } else { Err((f, "is NaN or infinite")) }
        };
        match self {
            Modifier::Cycles { .. } => Ok(()),
            Modifier::Stepped { step, offset, start, end } => {
                fin("frame_step", *step)?;
                if *step <= 0.0 {
                    return Err(("frame_step", "must be positive"));
                }
                fin("frame_offset", *offset)?;
                fin("frame_start", start.unwrap_or(0.0))?;
                fin("frame_end", end.unwrap_or(0.0))
            }
            Modifier::Generator { coefficients, .. } => {
                if coefficients.iter().all(|c| c.is_finite()) {
                    Ok(())
                } else {
                    Err(("coefficients", "contain NaN or infinity"))
                }
            }
            Modifier::FnGenerator {
                amplitude,
                phase_multiplier,
                phase_offset,
                value_offset,
                ..
            } => {
                fin("amplitude", *amplitude)?;
                fin("phase_multiplier", *phase_multiplier)?;
                fin("phase_offset", *phase_offset)?;
                fin("value_offset", *value_offset)
            }
        }
    }

    /// Stepped time remap: `(t′, dt′/dt)`.
    pub(crate) fn stepped(
        step: f64,
        offset: f64,
        start: Option<f64>,
        end: Option<f64>,
        t: f64,
    ) -> (f64, f64) {
        if start.is_some_and(|s| t < s) || end.is_some_and(|e| t > e) {
            return (t, 1.0);
        }
        (((t - offset) / step).trunc() * step + offset, 0.0)
    }

    /// Applies a value modifier to `(v, dv)` at remapped time `t` (with `dt′/dt = dt`).
    pub(crate) fn apply_value(&self, t: f64, dt: f64, v: (f64, f64)) -> (f64, f64) {
        match self {
            Modifier::Generator { coefficients, factorised, additive } => {
                let (g, dg) = if *factorised {
                    let mut val = 1.0;
                    let mut der = 0.0;
                    for pair in coefficients.chunks_exact(2) {
                        let f = pair[0] * t + pair[1];
                        der = der * f + val * pair[0];
                        val *= f;
                    }
                    (val, der)
                } else {
                    let mut val = 0.0;
                    let mut der = 0.0;
                    for &c in coefficients.iter().rev() {
                        der = der * t + val;
                        val = val * t + c;
                    }
                    (val, der)
                };
                let dg = dg * dt;
                if *additive { (v.0 + g, v.1 + dg) } else { (g, dg) }
            }
            Modifier::FnGenerator {
                function,
                amplitude,
                phase_multiplier,
                phase_offset,
                value_offset,
                additive,
            } => match function.eval(phase_multiplier * t + phase_offset) {
                Some((f, df)) => {
                    let g = amplitude * f + value_offset;
                    let dg = amplitude * df * phase_multiplier * dt;
                    if *additive { (v.0 + g, v.1 + dg) } else { (g, dg) }
                }
                None if *additive => v,
                None => (0.0, 0.0),
            },
            Modifier::Cycles { .. } | Modifier::Stepped { .. } => v,
        }
    }
}
