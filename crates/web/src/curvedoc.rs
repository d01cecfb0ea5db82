//! Edits of curve JSON files (the curves crate's Blender-compatible format, read by
//! `inbetween curve eval`): keys, handles, handle types, interpolation, easing and
//! extrapolation — everything a key of [`curves::Key`] carries.
//!
//! The file is edited as a JSON value: only the fields of the edited key (or the
//! extrapolation fields) change; every other field, known or not to the editor, is kept with
//! its value (numbers round-trip exactly). The text is written back pretty-printed with the
//! object fields in sorted order. The result is validated by [`curves::format::parse_curve`]
//! before it is accepted, so an edit never produces a file `inbetween curve eval` rejects.
//!
//! Handle drags follow Blender: dragging a handle of an automatic key (`AUTO`,
//! `AUTO_CLAMPED`) makes both of its handles `ALIGNED`; dragging a `VECTOR` handle makes that
//! handle `FREE`; when the other handle is `ALIGNED`, it turns to stay collinear, keeping its
//! length. Moving a key moves its handles with it.

use std::fmt;

use curves::format::{FormatError, keys_json, parse_curve_value};
use curves::{Channel, HandleType};
use serde_json::{Map, Value, json};

/// Why a curve edit failed.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveEditError {
    /// The file is not a curve file (or the edit made it invalid).
    Format(String),
    /// No key of that index.
    NoKey(usize),
    /// A value is not acceptable (named field and problem).
    Bad {
        /// The field.
        field: &'static str,
        /// The problem.
        message: String,
    },
}

impl fmt::Display for CurveEditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CurveEditError::Format(m) => write!(f, "curve file: {m}"),
            CurveEditError::NoKey(i) => write!(f, "no key #{i}"),
            CurveEditError::Bad { field, message } => write!(f, "{field}: {message}"),
        }
    }
}

impl std::error::Error for CurveEditError {}

fn fmt_err(e: &FormatError) -> CurveEditError {
    CurveEditError::Format(e.to_string())
}

/// Which handle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The left (incoming) handle.
    Left,
    /// The right (outgoing) handle.
    Right,
}

/// An edit of a curve file.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveEdit {
    /// Move key `index` to `(t, v)` (its handles move with it).
    MoveKey {
        /// The key.
        index: usize,
        /// New frame.
        t: f64,
        /// New value.
        v: f64,
    },
    /// Move a handle of key `index` to `(t, v)`.
    MoveHandle {
        /// The key.
        index: usize,
        /// Which handle.
        side: Side,
        /// Handle frame.
        t: f64,
        /// Handle value.
        v: f64,
    },
    /// Add a key (Bézier, auto-clamped) at `(t, v)`.
    AddKey {
        /// Frame.
        t: f64,
        /// Value.
        v: f64,
    },
    /// Delete keys (indices into the current keys).
    DeleteKeys(Vec<usize>),
    /// Set a key field: `interpolation`, `easing`, `handle_left_type`, `handle_right_type`
    /// or `handle_type` (both sides), to a name of the curve format.
    SetKeyField {
        /// The key.
        index: usize,
        /// The field.
        field: String,
        /// The name.
        value: String,
    },
    /// Set the extrapolation before and/or after the keys (`CONSTANT`, `LINEAR`, `CYCLE`,
    /// `CYCLE_OFFSET`, `OSCILLATE`).
    Extrapolation {
        /// Before the first key.
        before: Option<String>,
        /// After the last key.
        after: Option<String>,
    },
}

/// A curve file parsed for the editor: the JSON and the channel it makes.
#[derive(Clone, Debug)]
pub struct CurveDoc {
    /// The JSON value.
    pub json: Value,
    /// The channel (handles recalculated by the curves crate).
    pub channel: Channel,
}

impl CurveDoc {
    /// Parses a curve file.
    pub fn parse(text: &str) -> Result<CurveDoc, CurveEditError> {
        let json: Value =
            serde_json::from_str(text).map_err(|e| CurveEditError::Format(e.to_string()))?;
        let channel = parse_curve_value(&json).map_err(|e| fmt_err(&e))?.channel;
        Ok(CurveDoc { json, channel })
    }

    /// The file text.
    pub fn text(&self) -> String {
        let mut s = serde_json::to_string_pretty(&self.json).unwrap_or_default();
        s.push('\n');
        s
    }

    /// The keys as the editor shows them (computed handles, types, interpolation, easing).
    pub fn keys_json(&self) -> Value {
        keys_json(&self.channel)
    }

    /// The extrapolation names before and after.
    pub fn extrapolation(&self) -> (String, String) {
        let o = self.json.as_object();
        let get = |k: &str| {
            o.and_then(|o| o.get(k)).map(|v| match v {
                Value::String(s) => s.clone(),
                Value::Object(m) => {
                    m.get("mode").and_then(Value::as_str).unwrap_or("CONSTANT").to_string()
                }
                _ => "CONSTANT".to_string(),
            })
        };
        let both = get("extrapolation").unwrap_or_else(|| "CONSTANT".into());
        (
            get("extrapolation_before").unwrap_or_else(|| both.clone()),
            get("extrapolation_after").unwrap_or(both),
        )
    }

    /// Applies an edit; the document is unchanged when the result is not a valid curve.
    pub fn apply(&mut self, edit: &CurveEdit) -> Result<(), CurveEditError> {
        let mut json = self.json.clone();
        let computed = keys_json(&self.channel);
        let n = self.channel.keys().len();
        let root =
            json.as_object_mut().ok_or_else(|| CurveEditError::Format("not an object".into()))?;
        let keys = root
            .get_mut("keys")
            .and_then(Value::as_array_mut)
            .ok_or_else(|| CurveEditError::Format("no keys".into()))?;
        if keys.len() != n {
            return Err(CurveEditError::Format("key list changed".into()));
        }
        let finite = |x: f64, field: &'static str| {
            if x.is_finite() {
                Ok(x)
            } else {
                Err(CurveEditError::Bad { field, message: "must be a finite number".into() })
            }
        };
        match edit {
            CurveEdit::MoveKey { index, t, v } => {
                let (t, v) = (finite(*t, "t")?, finite(*v, "v")?);
                let k = keys
                    .get_mut(*index)
                    .and_then(Value::as_object_mut)
                    .ok_or(CurveEditError::NoKey(*index))?;
                let (t0, v0) = key_point(&computed, *index);
                k.remove("co");
                k.insert("t".into(), json!(t));
                k.insert("v".into(), json!(v));
                for h in ["handle_left", "handle_right"] {
                    if let Some(p) = k.get(h).and_then(point) {
                        k.insert(h.into(), json!([p.0 + t - t0, p.1 + v - v0]));
                    }
                }
            }
            CurveEdit::MoveHandle { index, side, t, v } => {
                let (t, v) = (finite(*t, "t")?, finite(*v, "v")?);
                let ck = computed.get(*index).ok_or(CurveEditError::NoKey(*index))?;
                let k = keys
                    .get_mut(*index)
                    .and_then(Value::as_object_mut)
                    .ok_or(CurveEditError::NoKey(*index))?;
                let (kt, kv) = key_point(&computed, *index);
                let (mine, other) = match side {
                    Side::Left => ("handle_left", "handle_right"),
                    Side::Right => ("handle_right", "handle_left"),
                };
                let ty = |f: &str| {
                    ck.get(f)
                        .and_then(Value::as_str)
                        .and_then(HandleType::from_name)
                        .unwrap_or(HandleType::AutoClamped)
                };
                let (mt, ot) = (ty(&format!("{mine}_type")), ty(&format!("{other}_type")));
                let (new_mt, new_ot) = if mt.is_auto() || ot.is_auto() {
                    (HandleType::Aligned, HandleType::Aligned)
                } else if mt == HandleType::Vector {
                    (HandleType::Free, ot)
                } else {
                    (mt, ot)
                };
                // A handle may not cross its key in time (the curve must stay a function).
                let t = match side {
                    Side::Left => t.min(kt),
                    Side::Right => t.max(kt),
                };
                k.insert(mine.into(), json!([t, v]));
                let op = ck.get(other).and_then(point).unwrap_or((kt, kv));
                let op = if new_ot == HandleType::Aligned {
                    let (dx, dy) = (t - kt, v - kv);
                    let d = (dx * dx + dy * dy).sqrt();
                    let len = ((op.0 - kt).powi(2) + (op.1 - kv).powi(2)).sqrt();
                    if d > 0.0 { (kt - dx / d * len, kv - dy / d * len) } else { op }
                } else {
                    op
                };
                k.insert(other.into(), json!([op.0, op.1]));
                k.insert(format!("{mine}_type"), json!(new_mt.name()));
                k.insert(format!("{other}_type"), json!(new_ot.name()));
            }
            CurveEdit::AddKey { t, v } => {
                let (t, v) = (finite(*t, "t")?, finite(*v, "v")?);
                let times: Vec<f64> = self.channel.keys().iter().map(|k| k.time).collect();
                if times.contains(&t) {
                    return Err(CurveEditError::Bad {
                        field: "t",
                        message: format!("a key exists at frame {t}"),
                    });
                }
                let at = times.iter().position(|&x| x > t).unwrap_or(n);
                let interp = self
                    .channel
                    .keys()
                    .get(at.saturating_sub(1))
                    .map_or("BEZIER", |k| k.interpolation.blender_name());
                keys.insert(at, json!({"t": t, "v": v, "interpolation": interp}));
            }
            CurveEdit::DeleteKeys(list) => {
                let mut l = list.clone();
                l.sort_unstable();
                l.dedup();
                if let Some(&bad) = l.iter().find(|&&i| i >= n) {
                    return Err(CurveEditError::NoKey(bad));
                }
                if l.len() >= n {
                    return Err(CurveEditError::Bad {
                        field: "keys",
                        message: "a curve keeps at least one key".into(),
                    });
                }
                for i in l.into_iter().rev() {
                    keys.remove(i);
                }
            }
            CurveEdit::SetKeyField { index, field, value } => {
                let k = keys
                    .get_mut(*index)
                    .and_then(Value::as_object_mut)
                    .ok_or(CurveEditError::NoKey(*index))?;
                match field.as_str() {
                    "interpolation" | "easing" | "handle_left_type" | "handle_right_type" => {
                        k.insert(field.clone(), json!(value));
                    }
                    "handle_type" => {
                        k.insert("handle_left_type".into(), json!(value));
                        k.insert("handle_right_type".into(), json!(value));
                    }
                    _ => {
                        return Err(CurveEditError::Bad {
                            field: "field",
                            message: format!("`{field}` is not an editable key field"),
                        });
                    }
                }
                // Handles of a FREE/ALIGNED key must be written out; take the computed ones.
                let ck = computed.get(*index).cloned().unwrap_or(Value::Null);
                for h in ["handle_left", "handle_right"] {
                    if !k.contains_key(h)
                        && let Some(p) = ck.get(h).and_then(point)
                    {
                        k.insert(h.into(), json!([p.0, p.1]));
                    }
                }
            }
            CurveEdit::Extrapolation { before, after } => {
                let both = root.remove("extrapolation");
                let set = |root: &mut Map<String, Value>, k: &str, v: &Option<String>| match v {
                    Some(v) => {
                        root.insert(k.into(), json!(v));
                    }
                    None => {
                        if let Some(b) = &both
                            && !root.contains_key(k)
                        {
                            root.insert(k.into(), b.clone());
                        }
                    }
                };
                set(root, "extrapolation_before", before);
                set(root, "extrapolation_after", after);
            }
        }
        let channel = parse_curve_value(&json).map_err(|e| fmt_err(&e))?.channel;
        self.json = json;
        self.channel = channel;
        Ok(())
    }
}

fn point(v: &Value) -> Option<(f64, f64)> {
    let a = v.as_array()?;
    Some((a.first()?.as_f64()?, a.get(1)?.as_f64()?))
}

fn key_point(computed: &Value, i: usize) -> (f64, f64) {
    computed.get(i).and_then(|k| k.get("co")).and_then(point).unwrap_or((0.0, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"{"name": "kept", "keys": [
        {"t": 1, "v": 0}, {"t": 11, "v": 10}, {"t": 21, "v": 0}]}"#;

    #[test]
    fn handle_drag_aligns_and_changes_the_curve() {
        let mut d = CurveDoc::parse(SRC).unwrap();
        let before = d.channel.eval(13.0);
        d.apply(&CurveEdit::MoveHandle { index: 1, side: Side::Right, t: 14.0, v: 13.0 }).unwrap();
        let k = &d.channel.keys()[1];
        assert_eq!((k.handle_right.x, k.handle_right.y), (14.0, 13.0));
        assert_eq!(k.handle_left_type, HandleType::Aligned);
        // The left handle is collinear with the right one through the key.
        let (l, r) = (k.handle_left - k.point(), k.handle_right - k.point());
        assert!((l.x * r.y - l.y * r.x).abs() < 1e-9 && l.dot(r) < 0.0);
        assert!(d.channel.eval(13.0) > before);
        // The text reads back to the same channel, and unknown fields are kept.
        let again = CurveDoc::parse(&d.text()).unwrap();
        assert_eq!(again.channel.eval(13.0), d.channel.eval(13.0));
        assert_eq!(again.json["name"], "kept");
    }

    #[test]
    fn keys_move_add_delete() {
        let mut d = CurveDoc::parse(SRC).unwrap();
        d.apply(&CurveEdit::MoveKey { index: 1, t: 12.0, v: 4.0 }).unwrap();
        assert_eq!(d.channel.eval(12.0), 4.0);
        d.apply(&CurveEdit::AddKey { t: 30.0, v: 2.0 }).unwrap();
        assert_eq!(d.channel.keys().len(), 4);
        assert!(d.apply(&CurveEdit::AddKey { t: 30.0, v: 1.0 }).is_err());
        d.apply(&CurveEdit::DeleteKeys(vec![0, 3])).unwrap();
        assert_eq!(d.channel.keys().len(), 2);
        assert!(d.apply(&CurveEdit::DeleteKeys(vec![0, 1])).is_err());
    }

    #[test]
    fn fields_and_extrapolation() {
        let mut d = CurveDoc::parse(SRC).unwrap();
        d.apply(&CurveEdit::SetKeyField {
            index: 0,
            field: "interpolation".into(),
            value: "LINEAR".into(),
        })
        .unwrap();
        assert_eq!(d.channel.eval(6.0), 5.0);
        d.apply(&CurveEdit::SetKeyField {
            index: 1,
            field: "interpolation".into(),
            value: "BACK".into(),
        })
        .unwrap();
        d.apply(&CurveEdit::SetKeyField {
            index: 1,
            field: "easing".into(),
            value: "EASE_IN".into(),
        })
        .unwrap();
        assert_eq!(d.channel.keys()[1].easing.blender_name(), "EASE_IN");
        assert!(
            d.apply(&CurveEdit::SetKeyField {
                index: 1,
                field: "easing".into(),
                value: "SIDEWAYS".into()
            })
            .is_err()
        );
        d.apply(&CurveEdit::Extrapolation { before: None, after: Some("CYCLE".into()) }).unwrap();
        assert_eq!(d.extrapolation(), ("CONSTANT".into(), "CYCLE".into()));
        // Cycle repeats the keyed range [1, 21].
        assert_eq!(d.channel.eval(26.0), d.channel.eval(6.0));
    }
}
