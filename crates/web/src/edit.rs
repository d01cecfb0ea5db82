//! Lossless edits of `.inb` text from the curve editor.
//!
//! The editor never regenerates a scene file: it parses the text with the script crate's
//! parser (every syntax node carries its byte span) and rewrites only the bytes of the
//! edited number, key or clause. Everything else — comments, blank lines, spacing, the order
//! of statements, `let` names used elsewhere — stays byte for byte.
//!
//! The editable keys are those of top-level `key` statements whose frame and value are
//! constant (numbers, `let` constants and arithmetic on them). Keys inside `repeat` and keys
//! whose value is an expression of other things are shown but not editable. Edits:
//!
//! - **move** a key: the frame term and the value term are replaced by numbers (the shortest
//!   text that reads back to the same `f64`). A value shared by all channels of a vector
//!   target (`key ball.position 0 at 1`) is expanded to `(x, y, z)` first, so the other
//!   channels keep their value.
//! - **delete** a key: the text `, v at f` of that key is removed (the whole statement, and its
//!   line when it is alone on it, for the last key).
//! - **add** a key: `, v at f` is appended to the channel's first key statement, or a new line
//!   `key object.attr v at f` is appended to the file.
//! - **interpolation**: `.inb` has one `interp` per statement. Setting it for a statement with
//!   one key (or for all its keys) rewrites or inserts the `interp NAME` clause; for one key of
//!   several, that key is moved out into its own statement `key TARGET v at f interp NAME`
//!   written after the original (keys of one channel from several statements form one curve,
//!   so the curve is unchanged but for that key's segment).

use std::collections::HashMap;
use std::fmt;

use scene::Scene;
use scene::expr::BinOp;
use script::ast::{Expr, ExprKind, Item, What};

/// Why an edit could not be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EditError {
    /// The text does not parse.
    Syntax,
    /// No key statement of that index.
    NoStatement(usize),
    /// The statement has no key of that index.
    NoKey {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
    },
    /// The statement has no channel of that index.
    NoComponent {
        /// The statement.
        stmt: usize,
        /// The component.
        comp: usize,
    },
    /// The scene has no channel of that name.
    NoChannel(String),
    /// A number is not finite.
    NotFinite(&'static str),
    /// The interpolation name is not one of the language's.
    BadInterpolation(String),
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EditError::Syntax => write!(f, "the scene has syntax errors; fix them first"),
            EditError::NoStatement(s) => write!(f, "no key statement #{s}"),
            EditError::NoKey { stmt, key } => write!(f, "key statement #{stmt} has no key #{key}"),
            EditError::NoComponent { stmt, comp } => {
                write!(f, "key statement #{stmt} has no channel #{comp}")
            }
            EditError::NoChannel(c) => write!(f, "no channel `{c}`"),
            EditError::NotFinite(w) => write!(f, "the {w} must be a finite number"),
            EditError::BadInterpolation(i) => write!(f, "unknown interpolation `{i}`"),
        }
    }
}

impl std::error::Error for EditError {}

/// One key of a key statement.
#[derive(Clone, Debug, PartialEq)]
pub struct StmtKey {
    /// The frame, when constant.
    pub frame: Option<f64>,
    /// One value per channel of the statement, when constant.
    pub values: Vec<Option<f64>>,
    /// Byte range of the frame term.
    pub frame_span: (usize, usize),
    /// Byte ranges of the value terms (one, shared, or one per channel).
    pub value_spans: Vec<(usize, usize)>,
}

/// A `key` statement of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyStatement {
    /// Its index among the file's key statements (top level first, in text order).
    pub index: usize,
    /// Whether its keys can be edited (top level, constant frames and values).
    pub editable: bool,
    /// The scene channels it keys, in value order.
    pub channels: Vec<String>,
    /// Its keys.
    pub keys: Vec<StmtKey>,
    /// The interpolation name (`linear` when none is written).
    pub interp: String,
    /// Byte range of the `interp NAME` name, when written.
    pub interp_span: Option<(usize, usize)>,
    /// Byte range of the target text.
    pub target_span: (usize, usize),
    /// Byte range of the whole statement.
    pub span: (usize, usize),
}

/// An edit of the curve editor.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyEdit {
    /// Move a key of a statement to a frame and/or a value of one channel.
    Move {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
        /// The channel within the statement (for the value).
        comp: usize,
        /// The new frame.
        frame: Option<f64>,
        /// The new value.
        value: Option<f64>,
    },
    /// Delete a key.
    Delete {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
    },
    /// Set the interpolation of one key (`Some`) or of every key of the statement.
    Interp {
        /// The statement.
        stmt: usize,
        /// The key.
        key: Option<usize>,
        /// `linear`, `step`, `smooth` or a Penner family name.
        name: String,
    },
    /// Add a key to a channel at a frame.
    Add {
        /// The channel name (`ball.tx`).
        channel: String,
        /// The frame.
        frame: f64,
        /// The value.
        value: f64,
    },
}

/// Interpolation names the language accepts (see `crates/script/docs/language.md`).
pub const INTERPOLATIONS: &[&str] = &[
    "linear", "step", "smooth", "sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back",
    "bounce", "elastic",
];

/// A number as `.inb` text: the shortest decimal that reads back to the same `f64`.
pub fn number(v: f64) -> String {
    if v == 0.0 { "0".to_string() } else { format!("{v}") }
}

fn sp(e: &Expr) -> (usize, usize) {
    (e.span.start as usize, e.span.end as usize)
}

fn const_eval(e: &Expr, lets: &HashMap<String, f64>) -> Option<f64> {
    let v = match &e.kind {
        ExprKind::Num(x) => *x,
        ExprKind::Name(n) => *lets.get(n)?,
        ExprKind::Neg(x) => -const_eval(x, lets)?,
        ExprKind::Bin(op, a, b) => {
            let (a, b) = (const_eval(a, lets)?, const_eval(b, lets)?);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow => a.powf(b),
                _ => return None,
            }
        }
        _ => return None,
    };
    v.is_finite().then_some(v)
}

/// The channel names of a target in the scene.
fn target_channels(scene: &Scene, object: &str, what: &What) -> Option<Vec<String>> {
    let id = scene.object(object)?;
    let o = scene.objects.get(id.index())?;
    let ids: Vec<scene::ChannelId> = match what {
        What::Position => o.transform[0..3].to_vec(),
        What::Scale => o.transform[6..9].to_vec(),
        What::Rotation(axes) if axes.is_empty() => o.transform[3..6].to_vec(),
        What::Rotation(axes) => {
            axes.iter().filter_map(|&a| o.transform.get(3 + a).copied()).collect()
        }
        What::Channel(attr) => vec![scene.channel(&format!("{object}.{}", attr.name))?],
    };
    Some(ids.iter().filter_map(|c| scene.channels.get(c.index()).map(|c| c.name.clone())).collect())
}

/// The key statements of `text` (which must parse; `scene` is the loaded scene, used to
/// name the channels). Statements inside `repeat` are listed as not editable.
pub fn key_statements(text: &str, scene: &Scene) -> Result<Vec<KeyStatement>, EditError> {
    let (items, errors) = script::parser::parse(text, 0);
    if !errors.is_empty() {
        return Err(EditError::Syntax);
    }
    let mut lets = HashMap::new();
    for it in &items {
        if let Item::Let(name, e, _) = it
            && let Some(v) = const_eval(e, &lets)
        {
            lets.insert(name.name.clone(), v);
        }
    }
    let mut out = Vec::new();
    collect(&items, scene, &lets, true, &mut out);
    Ok(out)
}

fn collect(
    items: &[Item],
    scene: &Scene,
    lets: &HashMap<String, f64>,
    top: bool,
    out: &mut Vec<KeyStatement>,
) {
    for it in items {
        match it {
            Item::Key { target, keys, interp, span, .. } => {
                let channels =
                    target_channels(scene, &target.object.name, &target.what).unwrap_or_default();
                let n = channels.len();
                let mut editable = top && n > 0;
                let mut ks = Vec::new();
                for (vals, f) in keys {
                    let frame = const_eval(f, lets);
                    let values: Vec<Option<f64>> = if vals.len() == n {
                        vals.iter().map(|v| const_eval(v, lets)).collect()
                    } else if vals.len() == 1 {
                        vec![const_eval(&vals[0], lets); n]
                    } else {
                        vec![None; n]
                    };
                    if frame.is_none() || values.iter().any(Option::is_none) {
                        editable = false;
                    }
                    ks.push(StmtKey {
                        frame,
                        values,
                        frame_span: sp(f),
                        value_spans: vals.iter().map(sp).collect(),
                    });
                }
                out.push(KeyStatement {
                    index: out.len(),
                    editable,
                    channels,
                    keys: ks,
                    interp: interp
                        .as_ref()
                        .map_or_else(|| "linear".to_string(), |i| i.name.clone()),
                    interp_span: interp
                        .as_ref()
                        .map(|i| (i.span.start as usize, i.span.end as usize)),
                    target_span: (target.span.start as usize, target.span.end as usize),
                    span: (span.start as usize, span.end as usize),
                });
            }
            Item::Repeat { body, .. } => collect(body, scene, lets, false, out),
            _ => {}
        }
    }
}

/// Replaces byte ranges of `text` (ranges must not overlap; insertions are empty ranges).
fn splice(text: &str, mut edits: Vec<(usize, usize, String)>) -> String {
    // Later starts first; at equal starts, insertions (empty ranges) before replacements.
    edits.sort_by(|a, b| b.0.cmp(&a.0).then((a.1 - a.0).cmp(&(b.1 - b.0))));
    let mut s = text.to_string();
    for (a, b, r) in edits {
        s.replace_range(a..b, &r);
    }
    s
}

fn finite(v: f64, what: &'static str) -> Result<f64, EditError> {
    if v.is_finite() { Ok(v) } else { Err(EditError::NotFinite(what)) }
}

/// The byte range removing key `k` of `st` from its list (`, v at f` or `v at f, `).
fn key_removal(st: &KeyStatement, k: usize) -> (usize, usize) {
    let start_of =
        |i: usize| st.keys[i].value_spans.first().map_or(st.keys[i].frame_span.0, |s| s.0);
    if k > 0 {
        (st.keys[k - 1].frame_span.1, st.keys[k].frame_span.1)
    } else {
        (start_of(0), start_of(1))
    }
}

/// The range of a whole statement, with its line when nothing else is on it.
fn statement_removal(text: &str, st: &KeyStatement) -> (usize, usize) {
    let (a, b) = st.span;
    let line_start = text[..a].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[b..].find('\n').map_or(text.len(), |i| b + i + 1);
    let before_blank = text[line_start..a].trim().is_empty();
    let after_blank = text[b..line_end].trim().is_empty();
    if before_blank && after_blank { (line_start, line_end) } else { (a, b) }
}

fn values_text(values: &[f64]) -> String {
    if values.len() == 1 {
        number(values[0])
    } else {
        format!("({})", values.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", "))
    }
}

/// Applies an edit to the text; `value_at(channel, frame)` gives the current value of a
/// channel (for the other channels of a vector key that is added).
pub fn apply(
    text: &str,
    scene: &Scene,
    edit: &KeyEdit,
    value_at: &dyn Fn(&str, f64) -> f64,
) -> Result<String, EditError> {
    let stmts = key_statements(text, scene)?;
    let get = |s: usize| stmts.get(s).ok_or(EditError::NoStatement(s));
    fn key_of(st: &KeyStatement, k: usize) -> Result<&StmtKey, EditError> {
        st.keys.get(k).ok_or(EditError::NoKey { stmt: st.index, key: k })
    }
    match edit {
        KeyEdit::Move { stmt, key, comp, frame, value } => {
            let st = get(*stmt)?;
            let k = key_of(st, *key)?;
            let mut edits = Vec::new();
            if let Some(f) = frame {
                let f = finite(*f, "frame")?;
                edits.push((k.frame_span.0, k.frame_span.1, number(f)));
            }
            if let Some(v) = value {
                let v = finite(*v, "value")?;
                let n = st.channels.len();
                if *comp >= n {
                    return Err(EditError::NoComponent { stmt: *stmt, comp: *comp });
                }
                if k.value_spans.len() == n {
                    let (a, b) = k.value_spans[*comp];
                    edits.push((a, b, number(v)));
                } else if let (Some(first), Some(last)) =
                    (k.value_spans.first(), k.value_spans.last())
                {
                    let mut vals: Vec<f64> = k.values.iter().map(|x| x.unwrap_or(0.0)).collect();
                    vals[*comp] = v;
                    edits.push((first.0, last.1, values_text(&vals)));
                }
            }
            Ok(splice(text, edits))
        }
        KeyEdit::Delete { stmt, key } => {
            let st = get(*stmt)?;
            key_of(st, *key)?;
            let (a, b) = if st.keys.len() == 1 {
                statement_removal(text, st)
            } else {
                key_removal(st, *key)
            };
            Ok(splice(text, vec![(a, b, String::new())]))
        }
        KeyEdit::Interp { stmt, key, name } => {
            if !INTERPOLATIONS.contains(&name.as_str()) {
                return Err(EditError::BadInterpolation(name.clone()));
            }
            let st = get(*stmt)?;
            let whole = match key {
                None => true,
                Some(k) => {
                    key_of(st, *k)?;
                    st.keys.len() == 1
                }
            };
            if whole {
                let e = match st.interp_span {
                    Some((a, b)) => (a, b, name.clone()),
                    None => {
                        let end = st.keys.last().map_or(st.span.1, |k| k.frame_span.1);
                        (end, end, format!(" interp {name}"))
                    }
                };
                return Ok(splice(text, vec![e]));
            }
            let k = key.unwrap_or(0);
            let kk = &st.keys[k];
            let vals = match (kk.value_spans.first(), kk.value_spans.last()) {
                (Some(a), Some(b)) => &text[a.0..b.1],
                _ => "0",
            };
            let line = format!(
                "\nkey {} {} at {} interp {name}",
                &text[st.target_span.0..st.target_span.1],
                vals,
                &text[kk.frame_span.0..kk.frame_span.1]
            );
            let (a, b) = key_removal(st, k);
            Ok(splice(text, vec![(a, b, String::new()), (st.span.1, st.span.1, line)]))
        }
        KeyEdit::Add { channel, frame, value } => {
            let f = finite(*frame, "frame")?;
            let v = finite(*value, "value")?;
            let Some(cid) = scene.channel(channel) else {
                return Err(EditError::NoChannel(channel.clone()));
            };
            let cname = &scene.channels[cid.index()].name;
            let st = stmts.iter().find(|s| s.editable && s.channels.iter().any(|c| c == cname));
            match st {
                Some(st) => {
                    let vals: Vec<f64> = st
                        .channels
                        .iter()
                        .map(|c| if c == cname { v } else { value_at(c, f) })
                        .collect();
                    let end = st.keys.last().map_or(st.span.1, |k| k.frame_span.1);
                    Ok(splice(
                        text,
                        vec![(end, end, format!(", {} at {}", values_text(&vals), number(f)))],
                    ))
                }
                None => {
                    let sep = if text.is_empty() || text.ends_with('\n') { "" } else { "\n" };
                    Ok(format!("{text}{sep}key {cname} {} at {}\n", number(v), number(f)))
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(text: &str) -> Scene {
        script::load("t.inb", text, &scene::NoAssets).unwrap().scene
    }

    fn eval(text: &str, ch: &str, f: f64) -> f64 {
        let s = scene(text);
        let id = s.channel(ch).unwrap();
        scene::Evaluator::new(s).evaluate(f).unwrap().value(id)
    }

    const SRC: &str = "# a door\nobject door   # the door\nobject lid\nlet top = 2\n\nkey door.tx 0 at 1, top at 11,   5 at 21 interp smooth  # three keys\nkey lid.position (1, 2, 3) at 1, 4 at 9\n";

    #[test]
    fn lists_keys_with_channels() {
        let s = scene(SRC);
        let st = key_statements(SRC, &s).unwrap();
        assert_eq!(st.len(), 2);
        assert_eq!(st[0].channels, ["door.tx"]);
        assert_eq!(st[0].keys[1].values, [Some(2.0)]);
        assert_eq!(st[0].interp, "smooth");
        assert_eq!(st[1].channels, ["lid.tx", "lid.ty", "lid.tz"]);
        assert_eq!(st[1].keys[1].values, [Some(4.0); 3]);
        assert!(st.iter().all(|s| s.editable));
    }

    #[test]
    fn move_rewrites_only_the_numbers() {
        let s = scene(SRC);
        let e = KeyEdit::Move { stmt: 0, key: 1, comp: 0, frame: Some(12.0), value: Some(2.5) };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("top at 11", "2.5 at 12"));
        // The shared value of a vector key expands so the other channels keep theirs.
        let e = KeyEdit::Move { stmt: 1, key: 1, comp: 1, frame: None, value: Some(-7.0) };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("4 at 9", "(4, -7, 4) at 9"));
        assert_eq!(eval(&out, "lid.ty", 9.0), -7.0);
        assert_eq!(eval(&out, "lid.tz", 9.0), 4.0);
    }

    #[test]
    fn delete_and_add_round_trip() {
        let s = scene(SRC);
        let out = apply(SRC, &s, &KeyEdit::Delete { stmt: 0, key: 0 }, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("0 at 1, top at 11", "top at 11"));
        let out2 = apply(SRC, &s, &KeyEdit::Delete { stmt: 0, key: 2 }, &|_, _| 0.0).unwrap();
        assert_eq!(out2, SRC.replace(",   5 at 21", ""));
        let s2 = scene(&out2);
        let add = KeyEdit::Add { channel: "door.translateX".into(), frame: 21.0, value: 5.0 };
        let out3 = apply(&out2, &s2, &add, &|_, _| 0.0).unwrap();
        assert_eq!(out3, SRC.replace(",   5 at 21", ", 5 at 21"));
        // Deleting the only key removes the statement's line.
        let one = "object a\nkey a.tx 3 at 1\nkey a.ty 1 at 1, 2 at 2\n";
        let out =
            apply(one, &scene(one), &KeyEdit::Delete { stmt: 0, key: 0 }, &|_, _| 0.0).unwrap();
        assert_eq!(out, "object a\nkey a.ty 1 at 1, 2 at 2\n");
    }

    #[test]
    fn interpolation_of_one_key_splits_the_statement() {
        let s = scene(SRC);
        let e = KeyEdit::Interp { stmt: 0, key: Some(1), name: "step".into() };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out.contains("key door.tx 0 at 1,   5 at 21 interp smooth\nkey door.tx top at 11 interp step  # three keys"), "{out}");
        // Frame 11 starts a held segment now: the value holds until frame 21.
        assert_eq!(eval(&out, "door.tx", 15.0), 2.0);
        let e = KeyEdit::Interp { stmt: 1, key: None, name: "smooth".into() };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out.ends_with("4 at 9 interp smooth\n"));
        let bad = KeyEdit::Interp { stmt: 1, key: None, name: "wobble".into() };
        assert!(matches!(apply(SRC, &s, &bad, &|_, _| 0.0), Err(EditError::BadInterpolation(_))));
    }

    /// Every key of a scene with comments, `let`s, vector and ANIMA forms moved to a new
    /// frame and value: the evaluator then reports the value at the frame, and the text
    /// differs from the original only inside the key's two terms.
    #[test]
    fn every_move_is_lossless_and_takes_effect() {
        let src = "# header comment\nobject a  # trailing\nobject b\nlet h = 3\n\n\
                   key a.tx 0 at 1,   h*2 at 10 , -1 at 20   # spaced\n\
                   key position b 1 2 3 at frame 1, 4 5 6 at frame 30 interp smooth\n\
                   key b.rz 90 at 5\n";
        let s = scene(src);
        let stmts = key_statements(src, &s).unwrap();
        for st in &stmts {
            for (ki, k) in st.keys.iter().enumerate() {
                for comp in 0..st.channels.len() {
                    let (frame, value) = (
                        k.frame.unwrap() + 0.0 + 2.0 * (ki as f64 + 1.0) - 1.0,
                        -7.25 + comp as f64,
                    );
                    // Keep frames distinct from the statement's other keys.
                    let frame = if st.keys.iter().any(|o| o.frame == Some(frame)) {
                        frame + 0.5
                    } else {
                        frame
                    };
                    let e = KeyEdit::Move {
                        stmt: st.index,
                        key: ki,
                        comp,
                        frame: Some(frame),
                        value: Some(value),
                    };
                    let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
                    assert_eq!(eval(&out, &st.channels[comp], frame), value, "{out}");
                    // Outside the edited terms the bytes are the same.
                    let first = k.value_spans.first().unwrap().0.min(k.frame_span.0);
                    let last = k.frame_span.1.max(k.value_spans.last().unwrap().1);
                    assert_eq!(&out[..first], &src[..first]);
                    let tail = src.len() - last;
                    assert_eq!(&out[out.len() - tail..], &src[last..]);
                }
            }
        }
    }

    #[test]
    fn numbers_read_back_exactly() {
        for v in [0.1, -2.5, 1.0 / 3.0, 1e-7, 12345.678] {
            let t = number(v);
            assert_eq!(t.parse::<f64>().unwrap(), v);
            assert!(!t.contains('e'));
        }
        assert_eq!(number(-0.0), "0");
    }
}
