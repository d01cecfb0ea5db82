//! The full-featured tier: Rhai, sandboxed.
//!
//! - `expr name rhai (in: a.tx, b.ty; out: c.rz) { … }` is an external program with declared
//!   inputs and outputs, so the dependency graph is known without running it. Each frame the
//!   script sees `frame`, `time`, `fps`, and one object map per object named in the
//!   declaration (`a.tx` reads an input; assigning `c.rz = …` writes an output, which starts
//!   at its rest value). A fresh scope is used every frame, so the block is stateless.
//! - `setup rhai { … }` runs once at load time with loops, functions, arrays and maps, and
//!   calls `emit("…")` to add `.inb` text to the scene (creating 500 objects in a ring, say).
//!   The text is parsed as a file of its own, so the scene stays a plain record.
//!
//! The sandbox: no file, network or process access exists in the engine; `import` resolves
//! nothing; `eval` is disabled; `print`/`debug` go nowhere; limits are counted in operations
//! (deterministic, never wall-clock): [`MAX_OPERATIONS`] per frame ([`MAX_SETUP_OPERATIONS`]
//! for setup scripts), call depth [`MAX_CALL_LEVELS`], expression depth 64, strings of 1 MiB,
//! arrays and maps of 100,000 items.
#![expect(clippy::result_large_err, reason = "a diagnostic is built once per mistake")]

use scene::Span;

use crate::diag::{Diagnostic, Sources};

/// Operations allowed per frame for an expression block.
pub const MAX_OPERATIONS: u64 = 1_000_000;
/// Operations allowed for a setup script.
pub const MAX_SETUP_OPERATIONS: u64 = 50_000_000;
/// Deepest function-call nesting.
pub const MAX_CALL_LEVELS: usize = 32;

#[cfg(feature = "rhai")]
mod imp {
    use std::sync::{Arc, Mutex};

    use rhai::{AST, Dynamic, Engine, Map, Position, Scope};
    use scene::{ChannelId, ExternalProgram, Span};

    use super::*;
    use crate::ast::ChanRef;

    pub(super) fn engine(max_ops: u64) -> Engine {
        let mut e = Engine::new();
        e.set_max_operations(max_ops);
        e.set_max_call_levels(MAX_CALL_LEVELS);
        e.set_max_expr_depths(64, 32);
        e.set_max_string_size(1 << 20);
        e.set_max_array_size(100_000);
        e.set_max_map_size(100_000);
        e.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
        e.disable_symbol("eval");
        e.on_print(|_| {});
        e.on_debug(|_, _, _| {});
        e
    }

    /// The absolute span of a Rhai position inside the code span.
    pub(super) fn locate(sources: &Sources, code: Span, pos: Position) -> Span {
        let text = sources.slice(code);
        let (Some(line), col) = (pos.line(), pos.position().unwrap_or(1)) else {
            return Span::new(code.file, code.start, code.start);
        };
        let mut off = 0usize;
        for (k, l) in text.split_inclusive('\n').enumerate() {
            if k + 1 == line {
                let c = l.char_indices().nth(col.saturating_sub(1)).map_or(l.len(), |x| x.0);
                off += c;
                break;
            }
            off += l.len();
        }
        let at = code.start + off.min(text.len()) as u32;
        Span::new(code.file, at, (at + 1).min(code.end.max(at)))
    }

    #[derive(Debug)]
    struct RhaiBlock {
        name: String,
        engine: Engine,
        ast: AST,
        inputs: Vec<(String, String)>,
        outputs: Vec<(String, String)>,
        objects: Vec<String>,
    }

    impl std::fmt::Debug for Wrapper {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "rhai block `{}`", self.0.name)
        }
    }

    struct Wrapper(RhaiBlock);

    impl ExternalProgram for Wrapper {
        fn run(
            &self,
            frame: f64,
            time: f64,
            inputs: &[f64],
            outputs: &mut [f64],
        ) -> Result<(), String> {
            let b = &self.0;
            let mut scope = Scope::new();
            scope.push("frame", frame);
            scope.push("time", time);
            let mut maps: Vec<Map> = vec![Map::new(); b.objects.len()];
            let idx = |o: &str| b.objects.iter().position(|x| x == o).unwrap_or(0);
            for ((o, a), v) in b.outputs.iter().zip(outputs.iter()) {
                maps[idx(o)].insert(a.as_str().into(), Dynamic::from_float(*v));
            }
            for ((o, a), v) in b.inputs.iter().zip(inputs) {
                maps[idx(o)].insert(a.as_str().into(), Dynamic::from_float(*v));
            }
            for (o, m) in b.objects.iter().zip(maps) {
                scope.push(o.as_str(), m);
            }
            b.engine.run_ast_with_scope(&mut scope, &b.ast).map_err(|e| describe(&e))?;
            for (k, (o, a)) in b.outputs.iter().enumerate() {
                let m = scope
                    .get_value::<Map>(o)
                    .ok_or_else(|| format!("`{o}` is no longer an object map"))?;
                let v = m.get(a.as_str()).ok_or_else(|| format!("output `{o}.{a}` was removed"))?;
                outputs[k] = if let Ok(f) = v.as_float() {
                    f
                } else if let Ok(i) = v.as_int() {
                    i as f64
                } else {
                    return Err(format!("output `{o}.{a}` is a {}, not a number", v.type_name()));
                };
            }
            Ok(())
        }
    }

    fn describe(e: &rhai::EvalAltResult) -> String {
        use rhai::EvalAltResult as E;
        match e {
            E::ErrorTooManyOperations(_) => {
                format!(
                    "stopped after {MAX_OPERATIONS} operations (an endless loop?); the sandbox limit is {MAX_OPERATIONS} operations per frame"
                )
            }
            E::ErrorStackOverflow(_) => {
                format!("calls nest deeper than {MAX_CALL_LEVELS} levels (endless recursion?)")
            }
            E::ErrorDataTooLarge(what, _) => format!("{what} grew beyond the sandbox limit"),
            _ => e.to_string(),
        }
    }

    pub(crate) fn compile_block(
        sources: &Sources,
        code: Span,
        name: &str,
        inputs: &[(ChannelId, ChanRef)],
        outputs: &[(ChannelId, ChanRef)],
    ) -> Result<Arc<dyn ExternalProgram>, Diagnostic> {
        let engine = engine(MAX_OPERATIONS);
        let ast = engine.compile(sources.slice(code)).map_err(|e| {
            let sp = locate(sources, code, e.position());
            Diagnostic::error("E0401", format!("Rhai: {}", e.err_type()), sp, "here")
        })?;
        let mut objects: Vec<String> = Vec::new();
        for (_, c) in inputs.iter().chain(outputs) {
            if !objects.iter().any(|o| c.object.name == *o) {
                objects.push(c.object.name.to_string());
            }
        }
        let pair = |c: &ChanRef| (c.object.name.to_string(), c.attr.name.to_string());
        Ok(Arc::new(Wrapper(RhaiBlock {
            name: name.into(),
            engine,
            ast,
            inputs: inputs.iter().map(|x| pair(&x.1)).collect(),
            outputs: outputs.iter().map(|x| pair(&x.1)).collect(),
            objects,
        })))
    }

    pub(super) fn run_setup(
        sources: &Sources,
        code: Span,
        span: Span,
    ) -> Result<String, Diagnostic> {
        let mut engine = engine(MAX_SETUP_OPERATIONS);
        let out = Arc::new(Mutex::new(String::new()));
        let o = Arc::clone(&out);
        engine.register_fn("emit", move |s: &str| {
            if let Ok(mut t) = o.lock() {
                t.push_str(s);
                t.push('\n');
            }
        });
        let ast = engine.compile(sources.slice(code)).map_err(|e| {
            let sp = locate(sources, code, e.position());
            Diagnostic::error("E0401", format!("Rhai: {}", e.err_type()), sp, "here")
        })?;
        engine.run_ast(&ast).map_err(|e| {
            let sp = locate(sources, code, e.position());
            let msg = match &*e {
                rhai::EvalAltResult::ErrorTooManyOperations(_) => {
                    format!("the setup script stopped after {MAX_SETUP_OPERATIONS} operations (an endless loop?)")
                }
                other => format!("the setup script failed: {}", describe(other)),
            };
            Diagnostic::error("E0403", msg, sp, "here").with_label(span, "in this setup script")
        })?;
        let text = out.lock().map(|t| t.clone()).unwrap_or_default();
        Ok(text)
    }
}

#[cfg(feature = "rhai")]
pub(crate) use imp::compile_block;

/// Runs a setup script and returns the `.inb` text it emitted.
#[cfg(feature = "rhai")]
pub(crate) fn run_setup(sources: &Sources, code: Span, span: Span) -> Result<String, Diagnostic> {
    imp::run_setup(sources, code, span)
}

#[cfg(not(feature = "rhai"))]
pub(crate) fn compile_block(
    _sources: &Sources,
    code: Span,
    _name: &str,
    _inputs: &[(scene::ChannelId, crate::ast::ChanRef)],
    _outputs: &[(scene::ChannelId, crate::ast::ChanRef)],
) -> Result<std::sync::Arc<dyn scene::ExternalProgram>, Diagnostic> {
    Err(Diagnostic::error(
        "E0400",
        "this build has no Rhai tier (cargo feature `rhai`)",
        code,
        "Rhai code",
    ))
}

#[cfg(not(feature = "rhai"))]
pub(crate) fn run_setup(_sources: &Sources, code: Span, _span: Span) -> Result<String, Diagnostic> {
    Err(Diagnostic::error(
        "E0400",
        "this build has no Rhai tier (cargo feature `rhai`)",
        code,
        "Rhai code",
    ))
}
