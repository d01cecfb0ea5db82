//! The animation languages of inbetween (Parent §4.2): the `.inb` scene language and its
//! compiler to a [`scene::Scene`].
//!
//! - ANIMA II's statements exactly as the chapter prints them (`set position ball 0 0 0 at
//!   frame 1`, `change rotation ball Z by 90 from frame 1 to frame 10`, …) and modern forms
//!   with easing, `key` lists, `repeat` and `let`; statements act in parallel.
//! - Tier-1 expressions (our own float-only language, compiled to closures): one-line
//!   bindings `a.rz = 10*b.tz + 90` and `expression { … }` blocks — the chapter's Maya
//!   expression runs as printed — with `init`, `state`, `prev()`, `a.x@(t)`, noise and
//!   seeded random; evaluated in dependency order with cycles refused at load.
//! - The full-featured tier through sandboxed Rhai ([`rhai_tier`]).
//! - Avars (keys, expressions, functions of time, CSV data), actors (`on msg { }`,
//!   `every frame { }`, `send`), cameras, dataflow nodes.
//! - [`diag`]: every error with file, line, column, the source line and a caret.
//!
//! The language reference with examples is `docs/language.md` in this crate.
//!
//! ```
//! let src = "object ball\nset position ball 0 0 0 at frame 1\nchange position ball to 10 0 0 from frame 1 to frame 11\n";
//! let loaded = inbetween_script::load("ball.inb", src, &scene::NoAssets).unwrap();
//! let id = loaded.scene.channel("ball.translateX").unwrap();
//! let mut ev = scene::Evaluator::new(loaded.scene);
//! assert_eq!(ev.evaluate(6.0).unwrap().value(id), 5.0);
//! ```

pub mod ast;
mod compile;
mod compiled;
pub mod diag;
pub mod lexer;
pub mod parser;
pub mod rhai_tier;

use scene::{AssetLoader, EvalError, NodeRegistry, Scene, Span};

pub use compile::{
    EASE_FAMILIES, EXTRAPOLATIONS, HANDLE_TYPES, channel_options, ease_family, ease_mode,
    ease_params, extrapolation, extrapolation_with, handle_type,
};
pub use compiled::{CompiledExpr, compile_expression, render_expression_errors};
pub use diag::{Diagnostic, Severity, Sources, render};

/// A loaded scene with its sources (for rendering later evaluation errors).
#[derive(Debug)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// The source files: the main file and any emitted by setup scripts.
    pub sources: Sources,
}

/// A scene that did not load: every error found.
#[derive(Debug)]
pub struct LoadFailure {
    /// The diagnostics.
    pub diagnostics: Vec<Diagnostic>,
    /// The sources they point into.
    pub sources: Sources,
}

impl LoadFailure {
    /// The diagnostics as text with source lines and carets.
    pub fn render(&self) -> String {
        render(&self.diagnostics, &self.sources)
    }
}

impl std::fmt::Display for LoadFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for LoadFailure {}

/// Loads a scene with the built-in node types.
pub fn load(name: &str, text: &str, loader: &dyn AssetLoader) -> Result<Loaded, LoadFailure> {
    load_with(name, text, loader, &NodeRegistry::with_builtins())
}

/// Loads a scene with the node types of `registry`.
pub fn load_with(
    name: &str,
    text: &str,
    loader: &dyn AssetLoader,
    registry: &NodeRegistry,
) -> Result<Loaded, LoadFailure> {
    let mut sources = Sources::new();
    let file = sources.add(name, text);
    let (mut items, errors) = parser::parse(text, file);
    let mut diags: Vec<Diagnostic> = errors.into_iter().map(parse_diag).collect();
    // Setup scripts run first; the text they emit is parsed as files of their own.
    let setups: Vec<(Span, Span)> = items
        .iter()
        .filter_map(
            |i| if let ast::Item::Setup(code, span) = i { Some((*code, *span)) } else { None },
        )
        .collect();
    items.retain(|i| !matches!(i, ast::Item::Setup(..)));
    if diags.is_empty() {
        for (code, span) in setups {
            match rhai_tier::run_setup(&sources, code, span) {
                Ok(text) => {
                    let (line, _) = sources.line_col(span);
                    let f = sources.add(&format!("{name} (setup script at line {line})"), &text);
                    let (more, errs) = parser::parse(&text, f);
                    diags.extend(errs.into_iter().map(parse_diag));
                    items.extend(more);
                }
                Err(d) => diags.push(d),
            }
        }
    }
    if !diags.is_empty() {
        return Err(LoadFailure { diagnostics: diags, sources });
    }
    let mut c = compile::Compiler::new(&sources, loader, registry);
    c.compile(&items);
    if !c.diags.is_empty() {
        let diagnostics = std::mem::take(&mut c.diags);
        drop(c);
        return Err(LoadFailure { diagnostics, sources });
    }
    let b = std::mem::take(&mut c.b);
    let result = b.build();
    drop(c);
    match result {
        Ok(scene) => Ok(Loaded { scene, sources }),
        Err(errors) => {
            let diagnostics = errors.iter().map(|e| compile::build_diag(e, &sources)).collect();
            Err(LoadFailure { diagnostics, sources })
        }
    }
}

fn parse_diag(e: parser::ParseError) -> Diagnostic {
    let mut d = Diagnostic::error("E0001", e.message, e.span, e.label);
    if let Some(h) = e.help {
        d = d.with_help(h);
    }
    d
}

/// A diagnostic for an error found while evaluating a frame.
pub fn eval_diagnostic(e: &EvalError) -> Diagnostic {
    match e {
        EvalError::Program { span, .. } => {
            Diagnostic::error("E0402", e.to_string(), *span, "this program failed")
        }
        EvalError::Node(scene::node::NodeError::Eval { span, .. }) => {
            Diagnostic::error("E0502", e.to_string(), *span, "this node failed")
        }
        _ => Diagnostic::error("E0400", e.to_string(), Span::default(), "while evaluating"),
    }
}
