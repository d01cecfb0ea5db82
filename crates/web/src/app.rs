//! The HTTP application: routing, the security checks of every request, and the JSON API.
//!
//! [`App::handle`] is a pure function of a [`Request`] (method, target, headers, body) to a
//! [`Response`], independent of the HTTP library, so every handler and every refusal is
//! tested without a socket (see `tests/it`).
//!
//! API (every `/api/` request needs the token, as header `X-Inbetween-Token` or query
//! parameter `token`; bodies are JSON):
//!
//! | request | answer |
//! | --- | --- |
//! | `GET /api/project` | the project's files (`.inb`, curve `.json`, morph `.json`) and the file opened at start |
//! | `GET /api/doc?path=P` | `{text, etag, autosave}` |
//! | `POST /api/save` `{path, text, etag, force}` | `{etag}`, or 409 `{error, disk_etag, disk_text}` |
//! | `POST /api/autosave` `{path, text}` | `{ok}` (writes `.NAME.autosave`) |
//! | `POST /api/scene` `{path, text, channels?}` | diagnostics, or key statements, curves and samples |
//! | `POST /api/scene/edit` `{path, text, edit, channels?}` | the edited text and its evaluation |
//! | `POST /api/curve` `{text}` / `POST /api/curve/edit` `{text, edit}` | keys, samples (and text) |
//! | `POST /api/gltf` `{path, text}` | the evaluated scene as GLB |
//! | `POST /api/cages` `{path, text}` | the lattice cages at every frame (`{frames, cages: [{name, object, edges, points}]}`) |
//! | `POST /api/morph` `{path, text, t, frame?}` | the morph frame at `t` (of output frame `frame` of an animated project) as PNG |
//! | `GET /api/file?path=P` | a project file (images for the morph panel) |

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde_json::{Value, json};

use crate::assets;
use crate::curvedoc::{CurveDoc, CurveEdit, Side};
use crate::edit::{self, KeyEdit};
use crate::security::{HostPolicy, Jail, Refusal, percent_decode, token_matches};
use crate::store::{self, StoreError};

/// The most frames one evaluation samples.
pub const MAX_FRAMES: usize = 20_000;

/// An HTTP request as the application sees it.
#[derive(Clone, Debug, Default)]
pub struct Request {
    /// `GET`, `POST`, …
    pub method: String,
    /// The request target: path and query (`/api/doc?path=a.inb`).
    pub target: String,
    /// Header names (any case) and values.
    pub headers: Vec<(String, String)>,
    /// The body (already limited to [`crate::security::MAX_BODY`]).
    pub body: Vec<u8>,
}

impl Request {
    /// A request without headers or body.
    pub fn new(method: &str, target: &str) -> Request {
        Request { method: method.into(), target: target.into(), ..Request::default() }
    }

    /// Adds a header.
    pub fn header(mut self, name: &str, value: &str) -> Request {
        self.headers.push((name.into(), value.into()));
        self
    }

    /// Sets a JSON body.
    pub fn json(mut self, v: &Value) -> Request {
        self.body = v.to_string().into_bytes();
        self
    }

    fn get_header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, v)| v.as_str())
    }
}

/// An HTTP response.
#[derive(Clone, Debug)]
pub struct Response {
    /// Status code.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: &'static str,
    /// The body.
    pub body: Vec<u8>,
}

impl Response {
    fn json(status: u16, v: &Value) -> Response {
        Response { status, content_type: "application/json", body: v.to_string().into_bytes() }
    }

    fn error(status: u16, message: &str) -> Response {
        Response::json(status, &json!({ "error": message }))
    }

    fn refused(r: &Refusal) -> Response {
        Response::error(r.status(), &r.to_string())
    }

    /// The body as JSON (`Null` when it is not JSON).
    pub fn body_json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or(Value::Null)
    }
}

/// Headers every response carries: no caching, no sniffing, no framing, no referrer (the
/// token is in the page URL), and a content security policy that allows only this origin.
pub const SECURITY_HEADERS: &[(&str, &str)] = &[
    ("Cache-Control", "no-store"),
    ("X-Content-Type-Options", "nosniff"),
    ("X-Frame-Options", "DENY"),
    ("Referrer-Policy", "no-referrer"),
    (
        "Content-Security-Policy",
        "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; connect-src 'self' blob: data:; frame-ancestors 'none'",
    ),
];

/// The editor application: the project folder, the token and the host policy.
#[derive(Debug)]
pub struct App {
    jail: Jail,
    token: String,
    hosts: HostPolicy,
    open: Option<String>,
    /// The node types, as `inbetween eval` has them (`nodes::registry`).
    registry: scene::NodeRegistry,
    /// The lattice cages of the last glTF request: a hash of its path and text, and the JSON
    /// answer of `/api/cages` for it (the preview asks right after the glTF).
    cages: Mutex<Option<(u64, Arc<Vec<u8>>)>>,
}

/// A JSON field error (400).
fn bad(msg: impl Into<String>) -> Response {
    Response::error(400, &msg.into())
}

fn str_field<'a>(v: &'a Value, k: &str) -> Result<&'a str, Response> {
    v.get(k).and_then(Value::as_str).ok_or_else(|| bad(format!("`{k}`: expected a string")))
}

fn num_field(v: &Value, k: &str) -> Result<f64, Response> {
    v.get(k).and_then(Value::as_f64).ok_or_else(|| bad(format!("`{k}`: expected a number")))
}

/// The `side` field of a handle edit: `left` or `right`.
fn side_field(v: &Value) -> Result<Side, Response> {
    match str_field(v, "side")? {
        "left" => Ok(Side::Left),
        "right" => Ok(Side::Right),
        s => Err(bad(format!("`side`: expected left or right, found `{s}`"))),
    }
}

fn idx_field(v: &Value, k: &str) -> Result<usize, Response> {
    v.get(k)
        .and_then(Value::as_u64)
        .map(|x| x as usize)
        .ok_or_else(|| bad(format!("`{k}`: expected an index")))
}

/// The kind of a project file, from its name and (for JSON) its fields.
fn file_kind(path: &Path) -> Option<&'static str> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "inb" => Some("scene"),
        "json" => {
            let text = std::fs::read_to_string(path).ok()?;
            let v: Value = serde_json::from_str(&text).ok()?;
            let morph_keys = v.get("keys").and_then(Value::as_array).is_some_and(|a| {
                a.iter().any(|k| k.get("pairs").is_some() || k.get("src_mesh").is_some())
            });
            if v.get("pairs").is_some() || v.get("src_mesh").is_some() || morph_keys {
                Some("morph")
            } else if v.get("keys").is_some_and(|k| {
                k.as_array().is_some_and(|a| a.iter().all(|k| k.get("pairs").is_none()))
            }) {
                Some("curve")
            } else {
                None
            }
        }
        "png" | "jpg" | "jpeg" => Some("image"),
        _ => None,
    }
}

/// The asset loader of scenes: files relative to the scene's folder, confined to the
/// project folder.
struct JailLoader<'a> {
    jail: &'a Jail,
    base: String,
}

impl JailLoader<'_> {
    fn resolve(&self, p: &str) -> Result<PathBuf, scene::LoadError> {
        let rel = if self.base.is_empty() { p.to_string() } else { format!("{}/{p}", self.base) };
        self.jail
            .existing(&rel)
            .map_err(|e| scene::LoadError { path: p.into(), reason: e.to_string() })
    }
}

impl scene::AssetLoader for JailLoader<'_> {
    fn load_text(&self, path: &str) -> Result<String, scene::LoadError> {
        std::fs::read_to_string(self.resolve(path)?)
            .map_err(|e| scene::LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_mesh(&self, path: &str) -> Result<geom::Mesh, scene::LoadError> {
        inbetween_io::read_mesh(&self.resolve(path)?)
            .map_err(|e| scene::LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_image(&self, path: &str) -> Result<geom::Raster, scene::LoadError> {
        inbetween_io::image::read(&self.resolve(path)?, &inbetween_io::Limits::default())
            .map_err(|e| scene::LoadError { path: path.into(), reason: e.to_string() })
    }
}

/// The diagnostics of a failed load as JSON, with end positions for inline marks.
fn diagnostics_json(diags: &[script::Diagnostic], sources: &script::Sources) -> Value {
    Value::Array(
        diags
            .iter()
            .map(|d| {
                let mut v: Value = serde_json::from_str(&d.to_json(sources)).unwrap_or(Value::Null);
                let sp = d.primary.0;
                let end = scene::Span::new(sp.file, sp.end, sp.end);
                let (el, ec) = sources.line_col(end);
                v["end_line"] = json!(el);
                v["end_column"] = json!(ec);
                v["in_main_file"] = json!(sp.file == 0);
                v["rendered"] = json!(script::render(std::slice::from_ref(d), sources));
                v
            })
            .collect(),
    )
}

/// Loads a scene for the API.
fn load_scene(
    jail: &Jail,
    registry: &scene::NodeRegistry,
    rel: &str,
    text: &str,
) -> Result<script::Loaded, Value> {
    let base = rel.rsplit_once('/').map_or(String::new(), |(d, _)| d.to_string());
    let loader = JailLoader { jail, base };
    script::load_with(rel, text, &loader, registry)
        .map_err(|f| diagnostics_json(&f.diagnostics, &f.sources))
}

/// The lattice cages of evaluated frames ([`scene::Frame::outputs`] of type
/// [`scene::Value::Lines`]): `{frames, cages: [{name, object, edges, points}]}`, `edges` flat
/// index pairs, `points` one flat `x, y, z` array per frame, in the object's local space.
/// The cages are those of the first frame; a frame without one repeats the previous points.
fn cages_json(scene: &scene::Scene, frames: &[scene::Frame]) -> Value {
    let lines = |f: &scene::Frame| -> Vec<(String, Arc<scene::Lines>)> {
        f.outputs
            .iter()
            .filter_map(|(n, v)| match v {
                scene::Value::Lines(l) => Some((n.clone(), Arc::clone(l))),
                _ => None,
            })
            .collect()
    };
    let Some(first) = frames.first() else { return json!({"frames": [], "cages": []}) };
    let per_frame: Vec<Vec<(String, Arc<scene::Lines>)>> = frames.iter().map(lines).collect();
    let cages: Vec<Value> = lines(first)
        .iter()
        .map(|(name, l0)| {
            let object = name.split_once('.').map_or(name.as_str(), |(o, _)| o);
            let object = scene.object(object).map(|_| object.to_string());
            let mut last: Vec<f64> = l0.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
            let points: Vec<Vec<f64>> = per_frame
                .iter()
                .map(|ls| {
                    if let Some((_, l)) = ls.iter().find(|(n, _)| n == name)
                        && l.points.len() == l0.points.len()
                    {
                        last = l.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
                    }
                    last.clone()
                })
                .collect();
            let edges: Vec<u32> = l0.edges.iter().flatten().copied().collect();
            json!({"name": name, "object": object, "edges": edges, "points": points})
        })
        .collect();
    json!({"frames": frames.iter().map(|f| f.frame).collect::<Vec<f64>>(), "cages": cages})
}

fn doc_hash(rel: &str, text: &str) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (rel, text).hash(&mut h);
    h.finish()
}

fn scene_frames(s: &scene::Settings) -> Vec<f64> {
    let (a, b) = (s.start, s.end.max(s.start));
    let n = ((b - a).floor() as usize + 1).min(MAX_FRAMES);
    (0..n).map(|i| a + i as f64).collect()
}

/// Evaluates a loaded scene: key statements, key curves with handles, samples.
fn scene_result(loaded: script::Loaded, text: &str, only: Option<&[String]>) -> Value {
    let t0 = Instant::now();
    let frames = scene_frames(&loaded.scene.settings);
    let stmts = edit::key_statements(text, &loaded.scene).unwrap_or_default();
    let settings = &loaded.scene.settings;
    let settings_json = json!({"fps": settings.fps, "start": settings.start, "end": settings.end});
    let names: Vec<String> = loaded.scene.channels.iter().map(|c| c.name.clone()).collect();
    let sources = loaded.sources;
    let mut ev = scene::Evaluator::new(loaded.scene);
    let mut values = Vec::with_capacity(frames.len());
    for &f in &frames {
        match ev.values(f) {
            Ok(v) => values.push(v),
            Err(e) => {
                let d = script::eval_diagnostic(&e);
                return json!({"ok": false, "diagnostics": diagnostics_json(&[d], &sources)});
            }
        }
    }
    // The key curves of the statements' constant keys, as the compiler builds them (same
    // keys, interpolations and handles), for their handles.
    let wanted = |c: &str| only.is_none_or(|o| o.iter().any(|x| x == c));
    let mut curves_json = serde_json::Map::new();
    for st in stmts.iter().filter(|s| s.channels.iter().any(|c| wanted(c))) {
        for c in st.channels.iter().filter(|c| wanted(c)) {
            if !curves_json.contains_key(c)
                && let Some(ch) = edit::channel_curve(&stmts, c)
            {
                curves_json.insert(c.clone(), curves::format::keys_json(&ch));
            }
        }
    }
    let channels: Vec<Value> = names
        .iter()
        .enumerate()
        .filter(|(_, n)| only.is_none_or(|o| o.iter().any(|x| x == *n)))
        .map(|(i, n)| json!({"name": n, "samples": values.iter().map(|v| v[i]).collect::<Vec<f64>>()}))
        .collect();
    // Only the statements of the requested channels (each keeps its index).
    let statements: Vec<Value> = stmts
        .iter()
        .filter(|s| s.channels.iter().any(|c| wanted(c)))
        .map(|s| {
            json!({
                "index": s.index, "editable": s.editable, "channels": s.channels, "interp": s.interp,
                "extrapolate": s.extrapolate.as_ref().map_or_else(
                    || json!({"pre": "constant", "post": "constant"}),
                    |x| json!({"pre": x.pre, "post": x.post}),
                ),
                "keys": s.keys.iter().map(|k| json!({
                    "frame": k.frame, "values": k.values,
                    "ease": k.ease.as_ref().map(|e| json!({"family": e.family, "mode": e.mode})),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "ok": true, "settings": settings_json, "frames": frames, "channels": channels,
        "all_channels": names, "statements": statements, "curves": curves_json,
        "eval_ms": t0.elapsed().as_secs_f64() * 1e3,
    })
}

fn key_edit(v: &Value) -> Result<KeyEdit, Response> {
    let op = str_field(v, "op")?;
    let opt = |k: &str| v.get(k).and_then(Value::as_f64);
    Ok(match op {
        "move" => KeyEdit::Move {
            stmt: idx_field(v, "stmt")?,
            key: idx_field(v, "key")?,
            comp: v.get("comp").and_then(Value::as_u64).unwrap_or(0) as usize,
            frame: opt("frame"),
            value: opt("value"),
        },
        "delete" => KeyEdit::Delete { stmt: idx_field(v, "stmt")?, key: idx_field(v, "key")? },
        "interp" => KeyEdit::Interp {
            stmt: idx_field(v, "stmt")?,
            key: v.get("key").and_then(Value::as_u64).map(|k| k as usize),
            name: str_field(v, "name")?.to_string(),
        },
        "handle" => KeyEdit::Handle {
            stmt: idx_field(v, "stmt")?,
            key: idx_field(v, "key")?,
            comp: v.get("comp").and_then(Value::as_u64).unwrap_or(0) as usize,
            side: side_field(v)?,
            t: num_field(v, "t")?,
            v: num_field(v, "v")?,
        },
        "ease" => KeyEdit::Ease {
            stmt: idx_field(v, "stmt")?,
            key: idx_field(v, "key")?,
            ease: match v.get("family").and_then(Value::as_str) {
                None | Some("") => None,
                Some(f) => Some((
                    f.to_string(),
                    v.get("mode").and_then(Value::as_str).unwrap_or("inout").to_string(),
                )),
            },
        },
        "extrapolate" => KeyEdit::Extrapolate {
            stmt: idx_field(v, "stmt")?,
            pre: str_field(v, "pre")?.to_string(),
            post: str_field(v, "post")?.to_string(),
        },
        "handle_type" => KeyEdit::HandleType {
            stmt: idx_field(v, "stmt")?,
            key: idx_field(v, "key")?,
            comp: v.get("comp").and_then(Value::as_u64).unwrap_or(0) as usize,
            name: str_field(v, "name")?.to_string(),
        },
        "lattice_point" => KeyEdit::LatticePoint {
            node: str_field(v, "node")?.to_string(),
            point: idx_field(v, "point")?,
            delta: {
                let d = v.get("delta").and_then(Value::as_array);
                let c = |i: usize| d.and_then(|d| d.get(i)).and_then(Value::as_f64);
                match (d.map(Vec::len), c(0), c(1), c(2)) {
                    (Some(3), Some(x), Some(y), Some(z)) => [x, y, z],
                    _ => return Err(bad("`delta`: expected 3 numbers")),
                }
            },
        },
        "add" => KeyEdit::Add {
            channel: str_field(v, "channel")?.to_string(),
            frame: num_field(v, "frame")?,
            value: num_field(v, "value")?,
        },
        other => return Err(bad(format!("`op`: unknown edit `{other}`"))),
    })
}

fn curve_edit(v: &Value) -> Result<CurveEdit, Response> {
    let op = str_field(v, "op")?;
    Ok(match op {
        "move_key" => CurveEdit::MoveKey {
            index: idx_field(v, "index")?,
            t: num_field(v, "t")?,
            v: num_field(v, "v")?,
        },
        "move_handle" => CurveEdit::MoveHandle {
            index: idx_field(v, "index")?,
            side: side_field(v)?,
            t: num_field(v, "t")?,
            v: num_field(v, "v")?,
        },
        "add_key" => CurveEdit::AddKey { t: num_field(v, "t")?, v: num_field(v, "v")? },
        "delete_keys" => CurveEdit::DeleteKeys(
            v.get("indices")
                .and_then(Value::as_array)
                .ok_or_else(|| bad("`indices`: expected an array"))?
                .iter()
                .filter_map(|x| x.as_u64().map(|x| x as usize))
                .collect(),
        ),
        "set_key" => CurveEdit::SetKeyField {
            index: idx_field(v, "index")?,
            field: str_field(v, "field")?.to_string(),
            value: str_field(v, "value")?.to_string(),
        },
        "extrapolation" => CurveEdit::Extrapolation {
            before: v.get("before").and_then(Value::as_str).map(str::to_string),
            after: v.get("after").and_then(Value::as_str).map(str::to_string),
        },
        other => return Err(bad(format!("`op`: unknown edit `{other}`"))),
    })
}

fn curve_result(d: &CurveDoc) -> Value {
    let (lo, hi) = d.channel.range().unwrap_or((0.0, 1.0));
    let pad = ((hi - lo) * 0.25).max(5.0);
    let (a, b) = ((lo - pad).floor(), (hi + pad).ceil());
    let n = (((b - a) * 4.0) as usize + 1).min(MAX_FRAMES);
    let mut c = d.channel.cursor();
    let samples: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let t = a + i as f64 * 0.25;
            [t, c.eval(t)]
        })
        .collect();
    let (before, after) = d.extrapolation();
    json!({"ok": true, "keys": d.keys_json(), "samples": samples,
           "extrapolation": {"before": before, "after": after}})
}

impl App {
    /// An application serving `root` with `token`, for a server on `bind:port`; `open` is a
    /// file (relative to `root`) the editor opens first.
    pub fn new(
        root: &Path,
        token: String,
        bind: &str,
        port: u16,
        open: Option<String>,
    ) -> std::io::Result<App> {
        Ok(App {
            jail: Jail::new(root)?,
            token,
            hosts: HostPolicy::new(bind, port),
            open,
            registry: nodes::registry(),
            cages: Mutex::new(None),
        })
    }

    /// The project folder.
    pub fn root(&self) -> &Path {
        self.jail.root()
    }

    /// Handles one request.
    pub fn handle(&self, req: &Request) -> Response {
        if let Err(r) = self.hosts.check_host(req.get_header("host")) {
            return Response::refused(&r);
        }
        if let Err(r) = self.hosts.check_origin(req.get_header("origin")) {
            return Response::refused(&r);
        }
        if req.get_header("sec-fetch-site").is_some_and(|s| s.eq_ignore_ascii_case("cross-site")) {
            return Response::refused(&Refusal::Origin("cross-site request".into()));
        }
        let (path, query) = req.target.split_once('?').unwrap_or((&req.target, ""));
        let mut params = HashMap::new();
        for kv in query.split('&').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
            match (percent_decode(k), percent_decode(v)) {
                (Some(k), Some(v)) => {
                    params.insert(k, v);
                }
                _ => return bad("query: not UTF-8"),
            }
        }
        if !path.starts_with("/api/") {
            if req.method != "GET" && req.method != "HEAD" {
                return Response::error(405, "method not allowed");
            }
            let name = if path == "/" { "index.html" } else { path.trim_start_matches('/') };
            return match assets::get(name) {
                Some((content_type, body)) => {
                    Response { status: 200, content_type, body: body.to_vec() }
                }
                None => Response::error(404, "not found"),
            };
        }
        let given = req.get_header("x-inbetween-token").or(params.get("token").map(String::as_str));
        if !given.is_some_and(|t| token_matches(t, &self.token)) {
            return Response::refused(&Refusal::Token);
        }
        let body: Value = if req.method == "POST" {
            match serde_json::from_slice(&req.body) {
                Ok(v) => v,
                Err(e) => return bad(format!("body: not JSON: {e}")),
            }
        } else {
            Value::Null
        };
        let r = match (req.method.as_str(), path) {
            ("GET", "/api/project") => Ok(self.project()),
            ("GET", "/api/doc") => self.doc(params.get("path").map(String::as_str).unwrap_or("")),
            ("GET", "/api/file") => self.file(params.get("path").map(String::as_str).unwrap_or("")),
            ("POST", "/api/save") => self.save(&body),
            ("POST", "/api/autosave") => self.autosave(&body),
            ("POST", "/api/scene") => self.scene(&body, None),
            ("POST", "/api/scene/edit") => body
                .get("edit")
                .ok_or_else(|| bad("`edit`: missing"))
                .and_then(key_edit)
                .and_then(|e| self.scene(&body, Some(e))),
            ("POST", "/api/curve") => self.curve(&body, None),
            ("POST", "/api/curve/edit") => body
                .get("edit")
                .ok_or_else(|| bad("`edit`: missing"))
                .and_then(curve_edit)
                .and_then(|e| self.curve(&body, Some(e))),
            ("POST", "/api/gltf") => self.gltf(&body),
            ("POST", "/api/cages") => self.cages(&body),
            ("POST", "/api/morph") => self.morph(&body),
            (
                _,
                "/api/project" | "/api/doc" | "/api/file" | "/api/save" | "/api/autosave"
                | "/api/scene" | "/api/scene/edit" | "/api/curve" | "/api/curve/edit" | "/api/gltf"
                | "/api/cages" | "/api/morph",
            ) => Err(Response::error(405, "method not allowed")),
            _ => Err(Response::error(404, "no such API")),
        };
        r.unwrap_or_else(|e| e)
    }

    fn project(&self) -> Response {
        let mut files = Vec::new();
        let mut stack = vec![self.jail.root().to_path_buf()];
        while let Some(dir) = stack.pop() {
            let Ok(rd) = std::fs::read_dir(&dir) else { continue };
            let mut entries: Vec<_> = rd.filter_map(Result::ok).collect();
            entries.sort_by_key(|e| e.file_name());
            for e in entries {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with('.') || name == "node_modules" || name == "target" {
                    continue;
                }
                let p = e.path();
                // Only entries that stay inside the project (symlinks resolved).
                let Ok(real) = p.canonicalize() else { continue };
                if !real.starts_with(self.jail.root()) {
                    continue;
                }
                if real.is_dir() {
                    if files.len() < 2000 && stack.len() < 200 {
                        stack.push(p);
                    }
                } else if let (Some(kind), Some(rel)) = (file_kind(&p), self.jail.relative(&p)) {
                    files.push(json!({"path": rel, "kind": kind}));
                }
            }
        }
        files.sort_by(|a, b| a["path"].as_str().cmp(&b["path"].as_str()));
        Response::json(200, &json!({"files": files, "open": self.open}))
    }

    fn doc(&self, rel: &str) -> Result<Response, Response> {
        let p = self.jail.existing(rel).map_err(|r| Response::refused(&r))?;
        let l = store::read(&p).map_err(|e| Response::error(404, &e.to_string()))?;
        let kind = file_kind(&p).unwrap_or("text");
        Ok(Response::json(
            200,
            &json!({"path": rel, "kind": kind, "text": l.text, "etag": l.etag, "autosave": l.autosave}),
        ))
    }

    fn file(&self, rel: &str) -> Result<Response, Response> {
        let p = self.jail.existing(rel).map_err(|r| Response::refused(&r))?;
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        let content_type = match ext.as_str() {
            "png" => "image/png",
            "jpg" | "jpeg" => "image/jpeg",
            "inb" | "txt" | "csv" => "text/plain; charset=utf-8",
            "json" => "application/json",
            _ => "application/octet-stream",
        };
        let body = std::fs::read(&p).map_err(|e| Response::error(404, &e.to_string()))?;
        Ok(Response { status: 200, content_type, body })
    }

    fn save(&self, b: &Value) -> Result<Response, Response> {
        let rel = str_field(b, "path")?;
        let text = str_field(b, "text")?;
        let base = b.get("etag").and_then(Value::as_str).unwrap_or("");
        let force = b.get("force").and_then(Value::as_bool).unwrap_or(false);
        let p = self.jail.writable(rel).map_err(|r| Response::refused(&r))?;
        match store::save(&p, text, base, force) {
            Ok(etag) => Ok(Response::json(200, &json!({"etag": etag}))),
            Err(StoreError::Conflict { disk_etag, disk_text }) => Err(Response::json(
                409,
                &json!({"error": "the file was changed on disk by another program", "disk_etag": disk_etag, "disk_text": disk_text}),
            )),
            Err(e) => Err(Response::error(500, &e.to_string())),
        }
    }

    fn autosave(&self, b: &Value) -> Result<Response, Response> {
        let rel = str_field(b, "path")?;
        let text = str_field(b, "text")?;
        let p = self.jail.writable(rel).map_err(|r| Response::refused(&r))?;
        // The side file is checked as a path of its own, too (it could be a symlink).
        let side = store::autosave_path(&p);
        let side_rel = self
            .jail
            .relative(&side)
            .ok_or_else(|| Response::refused(&Refusal::Path(rel.into())))?;
        self.jail.writable(&side_rel).map_err(|r| Response::refused(&r))?;
        store::autosave(&p, text).map_err(|e| Response::error(500, &e.to_string()))?;
        Ok(Response::json(200, &json!({"ok": true})))
    }

    fn scene(&self, b: &Value, edit: Option<KeyEdit>) -> Result<Response, Response> {
        let t0 = Instant::now();
        let rel = str_field(b, "path")?;
        self.jail.lexical_ok(rel).map_err(|r| Response::refused(&r))?;
        let mut text = str_field(b, "text")?.to_string();
        let only: Option<Vec<String>> = b
            .get("channels")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect());
        let mut loaded = match load_scene(&self.jail, &self.registry, rel, &text) {
            Ok(l) => l,
            Err(d) => {
                if edit.is_some() {
                    return Err(Response::json(
                        422,
                        &json!({"error": "the scene has errors", "diagnostics": d}),
                    ));
                }
                return Ok(Response::json(200, &json!({"ok": false, "diagnostics": d})));
            }
        };
        if let Some(e) = edit {
            // Current values at the frame of an added key (for the other channels of a
            // vector target), from a second copy of the scene.
            let mut at: Vec<f64> = Vec::new();
            if let KeyEdit::Add { frame, .. } = &e
                && let Ok(copy) = load_scene(&self.jail, &self.registry, rel, &text)
            {
                at = scene::Evaluator::new(copy.scene).values(*frame).unwrap_or_default();
            }
            let new = {
                let sc = &loaded.scene;
                let value_at = |c: &str, _f: f64| {
                    sc.channel(c).and_then(|id| at.get(id.index()).copied()).unwrap_or(0.0)
                };
                edit::apply(&text, sc, &e, &value_at)
            };
            text = new.map_err(|e| Response::error(422, &e.to_string()))?;
            loaded = match load_scene(&self.jail, &self.registry, rel, &text) {
                Ok(l) => l,
                Err(d) => {
                    return Ok(Response::json(
                        200,
                        &json!({"ok": false, "text": text, "diagnostics": d}),
                    ));
                }
            };
        }
        let mut r = scene_result(loaded, &text, only.as_deref());
        if b.get("names").and_then(Value::as_bool) == Some(false)
            && let Some(o) = r.as_object_mut()
        {
            o.remove("all_channels");
        }
        r["text"] = json!(text);
        r["server_ms"] = json!(t0.elapsed().as_secs_f64() * 1e3);
        Ok(Response::json(200, &r))
    }

    fn curve(&self, b: &Value, edit: Option<CurveEdit>) -> Result<Response, Response> {
        let t0 = Instant::now();
        let text = str_field(b, "text")?;
        let mut d = CurveDoc::parse(text).map_err(|e| Response::error(422, &e.to_string()))?;
        let mut out_text = text.to_string();
        if let Some(e) = edit {
            d.apply(&e).map_err(|e| Response::error(422, &e.to_string()))?;
            out_text = d.text();
        }
        let mut r = curve_result(&d);
        r["text"] = json!(out_text);
        r["server_ms"] = json!(t0.elapsed().as_secs_f64() * 1e3);
        Ok(Response::json(200, &r))
    }

    fn gltf(&self, b: &Value) -> Result<Response, Response> {
        let rel = str_field(b, "path")?;
        self.jail.lexical_ok(rel).map_err(|r| Response::refused(&r))?;
        let text = str_field(b, "text")?;
        let (ev, evaluated) = self.evaluate_scene(rel, text)?;
        let glb = export::scene_document(ev.scene(), &evaluated)
            .and_then(|d| d.to_glb())
            .map_err(|e| Response::error(422, &e.to_string()))?;
        let cages = cages_json(ev.scene(), &evaluated).to_string().into_bytes();
        if let Ok(mut c) = self.cages.lock() {
            *c = Some((doc_hash(rel, text), Arc::new(cages)));
        }
        Ok(Response { status: 200, content_type: "model/gltf-binary", body: glb })
    }

    /// Loads the scene text `text` (at `rel`) with the node registry and evaluates every
    /// frame of its range.
    fn evaluate_scene(
        &self,
        rel: &str,
        text: &str,
    ) -> Result<(scene::Evaluator, Vec<scene::Frame>), Response> {
        let loaded = load_scene(&self.jail, &self.registry, rel, text).map_err(|d| {
            Response::json(422, &json!({"error": "the scene has errors", "diagnostics": d}))
        })?;
        let frames = scene_frames(&loaded.scene.settings);
        let mut ev = scene::Evaluator::new(loaded.scene);
        let mut evaluated = Vec::with_capacity(frames.len());
        for f in frames {
            evaluated.push(ev.evaluate(f).map_err(|e| Response::error(422, &e.to_string()))?);
        }
        Ok((ev, evaluated))
    }

    /// The lattice cages of the scene at every frame (from the last glTF request's
    /// evaluation when it was of the same text).
    fn cages(&self, b: &Value) -> Result<Response, Response> {
        let rel = str_field(b, "path")?;
        self.jail.lexical_ok(rel).map_err(|r| Response::refused(&r))?;
        let text = str_field(b, "text")?;
        let key = doc_hash(rel, text);
        if let Ok(c) = self.cages.lock()
            && let Some((k, body)) = c.as_ref()
            && *k == key
        {
            return Ok(Response {
                status: 200,
                content_type: "application/json",
                body: body.as_ref().clone(),
            });
        }
        let (ev, evaluated) = self.evaluate_scene(rel, text)?;
        Ok(Response::json(200, &cages_json(ev.scene(), &evaluated)))
    }

    fn morph(&self, b: &Value) -> Result<Response, Response> {
        let rel = str_field(b, "path")?;
        self.jail.lexical_ok(rel).map_err(|r| Response::refused(&r))?;
        let text = str_field(b, "text")?;
        let t = num_field(b, "t")?;
        // The output frame (animated projects evaluate their keys there).
        let frame =
            b.get("frame").and_then(Value::as_u64).unwrap_or(0).min(u64::from(u32::MAX)) as u32;
        let project = morph::project::Project::from_json(text)
            .map_err(|e| Response::error(422, &e.to_string()))?;
        let base = rel.rsplit_once('/').map_or(String::new(), |(d, _)| format!("{d}/"));
        let image = |p: &Option<String>, which: &str| -> Result<geom::Raster, Response> {
            let p = p.as_ref().ok_or_else(|| {
                Response::error(
                    422,
                    &format!("the project names no image {which} (\"images\": {{\"a\", \"b\"}})"),
                )
            })?;
            let path =
                self.jail.existing(&format!("{base}{p}")).map_err(|r| Response::refused(&r))?;
            inbetween_io::image::read(&path, &inbetween_io::Limits::default())
                .map_err(|e| Response::error(422, &e.to_string()))
        };
        let a = image(&project.images.0, "a")?;
        let b_img = image(&project.images.1, "b")?;
        let frame = project
            .morph_frame(&a, &b_img, frame, t)
            .map_err(|e| Response::error(422, &e.to_string()))?;
        let png = inbetween_io::image::encode_png(&frame).map_err(|e| Response::error(500, &e))?;
        Ok(Response { status: 200, content_type: "image/png", body: png })
    }
}

impl Jail {
    /// Checks a path's form only (for names used as labels, not opened).
    pub(crate) fn lexical_ok(&self, rel: &str) -> Result<(), Refusal> {
        self.writable(rel).map(|_| ())
    }
}
