//! Integration tests of the editor's API and its defences, through [`App::handle`] (no
//! socket) and one through a real server on a free loopback port.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use inbetween_web::{App, Request};
use serde_json::{Value, json};

const TOKEN: &str = "0123456789abcdef0123456789abcdef";
const HOST: &str = "127.0.0.1:7777";

const SCENE: &str = "# bouncing\nobject ball\nframes 1..21\nkey ball.ty 0 at 1, 10 at 11, 0 at 21 interp smooth\nkey ball.tx 0 at 1, 5 at 21\n";

fn project(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("inb-web-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("ball.inb"), SCENE).unwrap();
    std::fs::write(
        d.join("curve.json"),
        r#"{"name": "c", "keys": [{"t": 1, "v": 0}, {"t": 11, "v": 10}, {"t": 21, "v": 0}]}"#,
    )
    .unwrap();
    d
}

fn app(root: &Path) -> App {
    App::new(root, TOKEN.into(), "127.0.0.1", 7777, Some("ball.inb".into())).unwrap()
}

fn get(target: &str) -> Request {
    Request::new("GET", target).header("Host", HOST).header("X-Inbetween-Token", TOKEN)
}

fn post(target: &str, body: &Value) -> Request {
    Request::new("POST", target)
        .header("Host", HOST)
        .header("Origin", "http://127.0.0.1:7777")
        .header("X-Inbetween-Token", TOKEN)
        .json(body)
}

#[test]
fn serves_the_page_and_assets_without_token_but_not_the_api() {
    let d = project("assets");
    let a = app(&d);
    let r = a.handle(&Request::new("GET", "/").header("Host", HOST));
    assert_eq!(r.status, 200);
    assert!(String::from_utf8_lossy(&r.body).contains("/assets/app.js"));
    let r =
        a.handle(&Request::new("GET", "/assets/vendor/three.module.min.js").header("Host", HOST));
    assert_eq!(r.status, 200);
    assert!(r.body.len() > 100_000);
    let r = a.handle(&Request::new("GET", "/api/project").header("Host", HOST));
    assert_eq!(r.status, 401);
    // Static assets come from the embedded table only: no file of the disk is reachable.
    for t in ["/ball.inb", "/../ball.inb", "/assets/../ball.inb", "/assets/%2e%2e/Cargo.toml"] {
        assert_eq!(a.handle(&Request::new("GET", t).header("Host", HOST)).status, 404, "{t}");
    }
}

#[test]
fn wrong_or_missing_token_is_refused() {
    let d = project("token");
    let a = app(&d);
    let base = Request::new("GET", "/api/doc?path=ball.inb").header("Host", HOST);
    assert_eq!(a.handle(&base).status, 401);
    assert_eq!(a.handle(&base.clone().header("X-Inbetween-Token", "0123")).status, 401);
    let wrong = "f123456789abcdef0123456789abcdef";
    assert_eq!(a.handle(&base.clone().header("X-Inbetween-Token", wrong)).status, 401);
    assert_eq!(a.handle(&base.clone().header("X-Inbetween-Token", TOKEN)).status, 200);
    let q =
        Request::new("GET", &format!("/api/doc?path=ball.inb&token={TOKEN}")).header("Host", HOST);
    assert_eq!(a.handle(&q).status, 200);
    // Writes need it too.
    let save = Request::new("POST", "/api/save")
        .header("Host", HOST)
        .json(&json!({"path": "ball.inb", "text": "x", "force": true}));
    assert_eq!(a.handle(&save).status, 401);
    assert_eq!(std::fs::read_to_string(d.join("ball.inb")).unwrap(), SCENE);
}

#[test]
fn foreign_host_and_origin_are_refused() {
    let d = project("host");
    let a = app(&d);
    // DNS rebinding: the attacker's name resolves to 127.0.0.1, the Host header keeps it.
    for h in ["evil.example:7777", "127.0.0.1:80", "localhost.evil.example:7777", ""] {
        let r = get("/api/project");
        let mut r2 = Request::new(&r.method, &r.target).header("X-Inbetween-Token", TOKEN);
        if !h.is_empty() {
            r2 = r2.header("Host", h);
        }
        assert_eq!(a.handle(&r2).status, 403, "host {h:?}");
    }
    for o in ["http://evil.example", "https://127.0.0.1:7777", "null", "http://127.0.0.1:7778"] {
        let r = get("/api/project").header("Origin", o);
        assert_eq!(a.handle(&r).status, 403, "origin {o}");
    }
    let r = get("/api/project").header("Sec-Fetch-Site", "cross-site");
    assert_eq!(a.handle(&r).status, 403);
    assert_eq!(
        a.handle(&get("/api/project").header("Origin", "http://localhost:7777")).status,
        200
    );
}

#[test]
fn paths_outside_the_project_are_refused() {
    let d = project("paths");
    let outside =
        d.with_file_name(format!("{}-secret.txt", d.file_name().unwrap().to_string_lossy()));
    std::fs::write(&outside, "secret").unwrap();
    let a = app(&d);
    let name = outside.file_name().unwrap().to_string_lossy().into_owned();
    let abs = outside.display().to_string();
    for p in [
        format!("../{name}"),
        format!("..%2f{name}"),
        format!("..%2F{name}"),
        format!("sub%2f..%2f..%2f{name}"),
        format!("sub/../../{name}"),
        abs.clone(),
        "%2fetc%2fpasswd".to_string(),
        "ball.inb%00.png".to_string(),
        "..\\ball.inb".to_string(),
    ] {
        for t in [format!("/api/doc?path={p}"), format!("/api/file?path={p}")] {
            let r = a.handle(&get(&t));
            assert_eq!(r.status, 403, "{t}: {}", String::from_utf8_lossy(&r.body));
            assert!(!String::from_utf8_lossy(&r.body).contains("secret\""));
        }
        let w = a.handle(&post(
            "/api/save",
            &json!({"path": percent(&p), "text": "pwned", "force": true}),
        ));
        assert_eq!(w.status, 403, "save {p}");
        let w = a.handle(&post("/api/autosave", &json!({"path": percent(&p), "text": "pwned"})));
        assert_eq!(w.status, 403, "autosave {p}");
    }
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "secret");
    // Scene assets load through the same confinement.
    std::fs::write(&outside, "1\n2\n").unwrap();
    let scene = format!("object ball\navar ball.d from \"../{name}\" column 1\n");
    let r = a.handle(&post("/api/scene", &json!({"path": "ball.inb", "text": scene}))).body_json();
    assert_eq!(r["ok"], false, "{r}");
    assert!(
        r["diagnostics"][0]["message"].as_str().unwrap().contains("outside the project folder"),
        "{r}"
    );
    // A double-encoded `..` is a literal file name inside the project, not a way out.
    let r = a.handle(&get(&format!("/api/doc?path=%252e%252e%252f{name}")));
    assert_ne!(r.status, 200);
}

/// The value the JSON body would carry (the server decodes query strings, not JSON).
fn percent(p: &str) -> String {
    inbetween_web::security::percent_decode(p).unwrap_or_default()
}

#[cfg(unix)]
#[test]
fn symlinks_out_of_the_project_are_refused() {
    let d = project("symlink");
    let outside = std::env::temp_dir().join(format!("inb-web-it-{}-outside", std::process::id()));
    let _ = std::fs::remove_dir_all(&outside);
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("secret.inb"), "object stolen\n").unwrap();
    std::os::unix::fs::symlink(outside.join("secret.inb"), d.join("link.inb")).unwrap();
    std::os::unix::fs::symlink(&outside, d.join("linkdir")).unwrap();
    let a = app(&d);
    for p in ["link.inb", "linkdir/secret.inb"] {
        assert_eq!(a.handle(&get(&format!("/api/doc?path={p}"))).status, 403, "{p}");
        assert_eq!(a.handle(&get(&format!("/api/file?path={p}"))).status, 403, "{p}");
        let w = a.handle(&post("/api/save", &json!({"path": p, "text": "x", "force": true})));
        assert_eq!(w.status, 403, "save {p}");
    }
    let w = a.handle(&post(
        "/api/save",
        &json!({"path": "linkdir/new.inb", "text": "x", "force": true}),
    ));
    assert_eq!(w.status, 403);
    assert!(!outside.join("new.inb").exists());
    assert_eq!(std::fs::read_to_string(outside.join("secret.inb")).unwrap(), "object stolen\n");
    // The project listing does not follow the links out either.
    let files = a.handle(&get("/api/project")).body_json();
    let paths: Vec<&str> =
        files["files"].as_array().unwrap().iter().map(|f| f["path"].as_str().unwrap()).collect();
    assert_eq!(paths, ["ball.inb", "curve.json"]);
}

#[test]
fn save_detects_changes_on_disk_and_autosaves() {
    let d = project("save");
    let a = app(&d);
    let doc = a.handle(&get("/api/doc?path=ball.inb")).body_json();
    let etag = doc["etag"].as_str().unwrap().to_string();
    assert_eq!(doc["text"], SCENE);
    let mine = SCENE.replace("10 at 11", "12 at 11");
    let r = a.handle(&post("/api/autosave", &json!({"path": "ball.inb", "text": mine})));
    assert_eq!(r.status, 200);
    assert_eq!(a.handle(&get("/api/doc?path=ball.inb")).body_json()["autosave"], json!(mine));
    // Another program changes the file: the save is refused and the file is kept.
    std::fs::write(d.join("ball.inb"), "object other\n").unwrap();
    let r = a.handle(&post("/api/save", &json!({"path": "ball.inb", "text": mine, "etag": etag})));
    assert_eq!(r.status, 409);
    assert_eq!(r.body_json()["disk_text"], "object other\n");
    assert_eq!(std::fs::read_to_string(d.join("ball.inb")).unwrap(), "object other\n");
    // With the new tag (after the user has seen the disk version) it saves.
    let disk = r.body_json()["disk_etag"].as_str().unwrap().to_string();
    let r = a.handle(&post("/api/save", &json!({"path": "ball.inb", "text": mine, "etag": disk})));
    assert_eq!(r.status, 200);
    assert_eq!(std::fs::read_to_string(d.join("ball.inb")).unwrap(), mine);
    assert!(!d.join(".ball.inb.autosave").exists());
}

#[test]
fn oversized_bodies_are_refused_by_the_server() {
    let d = project("size");
    let mut cfg = inbetween_web::Config::new(&d);
    cfg.workers = 1;
    let running = inbetween_web::start(&cfg).unwrap();
    let port = running.port;
    let token = running.token.clone();
    let send = |req: &[u8]| {
        let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.write_all(req).unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        out
    };
    // Declared too large: refused before the body is read.
    let big = format!(
        "POST /api/save HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Inbetween-Token: {token}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        inbetween_web::security::MAX_BODY + 1
    );
    let r = send(big.as_bytes());
    assert!(r.starts_with("HTTP/1.1 413"), "{r}");
    // A real request over the socket works, with the security headers.
    let ok = format!(
        "GET /api/project HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Inbetween-Token: {token}\r\nConnection: close\r\n\r\n"
    );
    let r = send(ok.as_bytes());
    assert!(r.starts_with("HTTP/1.1 200"), "{r}");
    assert!(
        r.contains("Referrer-Policy: no-referrer") || r.contains("referrer-policy: no-referrer"),
        "{r}"
    );
    let bad_host =
        format!("GET / HTTP/1.1\r\nHost: evil.example:{port}\r\nConnection: close\r\n\r\n");
    assert!(send(bad_host.as_bytes()).starts_with("HTTP/1.1 403"));
    running.stop();
}

#[test]
fn scene_eval_edit_round_trip_matches_the_evaluator() {
    let d = project("edit");
    let a = app(&d);
    let r = a.handle(&post("/api/scene", &json!({"path": "ball.inb", "text": SCENE}))).body_json();
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(r["statements"][0]["channels"], json!(["ball.ty"]));
    let ty = r["channels"].as_array().unwrap().iter().find(|c| c["name"] == "ball.ty").unwrap();
    assert_eq!(ty["samples"][10], 10.0);
    // Drag the middle key to frame 9, value 12.5: only those numbers change in the text.
    let edit = json!({"op": "move", "stmt": 0, "key": 1, "comp": 0, "frame": 9, "value": 12.5});
    let r = a
        .handle(&post("/api/scene/edit", &json!({"path": "ball.inb", "text": SCENE, "edit": edit})))
        .body_json();
    let text = r["text"].as_str().unwrap();
    assert_eq!(text, SCENE.replace("10 at 11", "12.5 at 9"));
    let ty = r["channels"].as_array().unwrap().iter().find(|c| c["name"] == "ball.ty").unwrap();
    assert_eq!(ty["samples"][8], 12.5);
    // The values equal those of the scene crate's evaluator on the new text.
    let loaded = script::load("ball.inb", text, &scene::NoAssets).unwrap();
    let id = loaded.scene.channel("ball.ty").unwrap();
    let mut ev = scene::Evaluator::new(loaded.scene);
    for f in 1..=21 {
        assert_eq!(
            ty["samples"][f - 1].as_f64().unwrap(),
            ev.evaluate(f as f64).unwrap().value(id)
        );
    }
    // An error shows with line and column.
    let bad = SCENE.replace("interp smooth", "interp wobbly");
    let r = a.handle(&post("/api/scene", &json!({"path": "ball.inb", "text": bad}))).body_json();
    assert_eq!(r["ok"], false);
    assert_eq!(r["diagnostics"][0]["line"], 4);
    assert_eq!(r["diagnostics"][0]["column"], 46);
}

#[test]
fn curve_handle_drag_and_gltf() {
    let d = project("curve");
    let a = app(&d);
    let text = std::fs::read_to_string(d.join("curve.json")).unwrap();
    let edit = json!({"op": "move_handle", "index": 1, "side": "right", "t": 14, "v": 13});
    let r = a.handle(&post("/api/curve/edit", &json!({"text": text, "edit": edit}))).body_json();
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(r["keys"][1]["handle_right"], json!([14.0, 13.0]));
    assert_eq!(r["keys"][1]["handle_left_type"], "ALIGNED");
    let parsed = curves::format::parse_curve(r["text"].as_str().unwrap()).unwrap();
    assert_eq!(parsed.channel.keys()[1].handle_right.y, 13.0);
    // The glTF of the scene is a GLB.
    let r = a.handle(&post("/api/gltf", &json!({"path": "ball.inb", "text": SCENE})));
    assert_eq!(r.status, 200);
    assert_eq!(&r.body[..4], b"glTF");
}

#[test]
fn every_edit_op_through_the_api_and_bad_requests() {
    let d = project("ops");
    let a = app(&d);
    let edit = |text: &str, e: Value| {
        a.handle(&post("/api/scene/edit", &json!({"path": "ball.inb", "text": text, "edit": e})))
    };
    let r = edit(SCENE, json!({"op": "add", "channel": "ball.ty", "frame": 30, "value": 2}))
        .body_json();
    let text = r["text"].as_str().unwrap().to_string();
    assert_eq!(text, SCENE.replace("0 at 21 interp smooth", "0 at 21, 2 at 30 interp smooth"));
    let r = edit(&text, json!({"op": "delete", "stmt": 0, "key": 3})).body_json();
    assert_eq!(r["text"], SCENE);
    let r = edit(SCENE, json!({"op": "interp", "stmt": 1, "name": "step"})).body_json();
    assert_eq!(r["text"], SCENE.replace("5 at 21\n", "5 at 21 interp step\n"));
    assert_eq!(r["ok"], true);
    // Curve fields and extrapolation.
    let ct = std::fs::read_to_string(d.join("curve.json")).unwrap();
    let ce = |text: &str, e: Value| {
        a.handle(&post("/api/curve/edit", &json!({"text": text, "edit": e})))
    };
    let r =
        ce(&ct, json!({"op": "set_key", "index": 0, "field": "handle_type", "value": "VECTOR"}))
            .body_json();
    assert_eq!(r["keys"][0]["handle_right_type"], "VECTOR");
    let r = ce(r["text"].as_str().unwrap(), json!({"op": "extrapolation", "before": "LINEAR"}))
        .body_json();
    assert_eq!(r["extrapolation"]["before"], "LINEAR");
    let r =
        ce(r["text"].as_str().unwrap(), json!({"op": "delete_keys", "indices": [2]})).body_json();
    assert_eq!(r["keys"].as_array().unwrap().len(), 2);
    // Bad requests name the problem.
    assert_eq!(edit(SCENE, json!({"op": "fly"})).status, 400);
    assert_eq!(edit(SCENE, json!({"op": "move", "key": 0})).status, 400);
    assert_eq!(edit(SCENE, json!({"op": "move", "stmt": 9, "key": 0, "frame": 2})).status, 422);
    assert_eq!(
        ce(&ct, json!({"op": "set_key", "index": 0, "field": "colour", "value": "red"})).status,
        422
    );
    let mut raw = post("/api/scene", &json!({}));
    raw.body = b"{not json".to_vec();
    assert_eq!(a.handle(&raw).status, 400);
    assert_eq!(a.handle(&get("/api/nothing")).status, 404);
    assert_eq!(a.handle(&get("/api/save")).status, 405);
    assert_eq!(a.handle(&post("/", &json!({}))).status, 405);
    // A project file list with kinds.
    let p = a.handle(&get("/api/project")).body_json();
    assert_eq!(p["open"], "ball.inb");
    assert_eq!(p["files"][0], json!({"path": "ball.inb", "kind": "scene"}));
    assert_eq!(p["files"][1], json!({"path": "curve.json", "kind": "curve"}));
}

#[test]
fn handle_edits_through_the_api() {
    let d = project("handles");
    let a = app(&d);
    let edit = |text: &str, e: Value| {
        a.handle(&post("/api/scene/edit", &json!({"path": "ball.inb", "text": text, "edit": e})))
    };
    // The middle key's right handle to (13, 12): aligned, the left turned to oppose it.
    let r = edit(
        SCENE,
        json!({"op": "handle", "stmt": 0, "key": 1, "side": "right", "t": 13, "v": 12}),
    )
    .body_json();
    assert_eq!(r["ok"], true, "{r}");
    let text = r["text"].as_str().unwrap();
    assert!(
        text.starts_with(
            "# bouncing\nobject ball\nframes 1..21\nkey ball.ty 0 at 1, 10 at 11 handles aligned ("
        ),
        "{text}"
    );
    assert!(
        text.ends_with(") (2, 2), 0 at 21 interp smooth\nkey ball.tx 0 at 1, 5 at 21\n"),
        "{text}"
    );
    let k = &r["curves"]["ball.ty"][1];
    assert_eq!(k["handle_right"], json!([13.0, 12.0]));
    assert_eq!(
        (k["handle_left_type"].as_str(), k["handle_right_type"].as_str()),
        (Some("ALIGNED"), Some("ALIGNED"))
    );
    // The samples are the evaluator's on the new text.
    let s = script::load("ball.inb", text, &scene::NoAssets).unwrap().scene;
    let id = s.channel("ball.ty").unwrap();
    let v13 = scene::Evaluator::new(s).evaluate(13.0).unwrap().value(id);
    let ty = r["channels"].as_array().unwrap().iter().find(|c| c["name"] == "ball.ty").unwrap();
    assert_eq!(ty["samples"][12].as_f64(), Some(v13));
    // Handle types; bad sides and names; vector keys.
    let r = edit(SCENE, json!({"op": "handle_type", "stmt": 0, "key": 0, "name": "vector"}))
        .body_json();
    assert_eq!(r["text"], SCENE.replace("0 at 1, 10", "0 at 1 handles vector, 10"));
    assert_eq!(
        edit(SCENE, json!({"op": "handle", "stmt": 0, "key": 1, "side": "up", "t": 1, "v": 1}))
            .status,
        400
    );
    assert_eq!(
        edit(SCENE, json!({"op": "handle_type", "stmt": 0, "key": 1, "name": "bent"})).status,
        422
    );
    // A vector key: the drag writes the part of the dragged channel (`comp`), the other
    // channels keep their handles.
    let vec_scene = "object ball\nkey ball.position 0 at 1, 1 at 9 interp smooth\n";
    let r = edit(
        vec_scene,
        json!({"op": "handle", "stmt": 0, "key": 0, "comp": 1, "side": "right", "t": 3, "v": 1}),
    );
    assert_eq!(r.status, 200);
    let text = r.body_json()["text"].as_str().unwrap().to_string();
    assert!(
        text.starts_with("object ball\nkey ball.position 0 at 1 handles y aligned ("),
        "{text}"
    );
    assert!(text.ends_with(") (2, 1), 1 at 9 interp smooth\n"), "{text}");
    let s = script::load("v.inb", &text, &scene::NoAssets).unwrap().scene;
    let (tx, ty) = (s.channel("ball.tx").unwrap(), s.channel("ball.ty").unwrap());
    let mut ev = scene::Evaluator::new(s);
    let f = ev.evaluate(3.0).unwrap();
    assert!(f.value(ty) > f.value(tx), "ty rises along its dragged handle");
    let r = edit(
        vec_scene,
        json!({"op": "handle", "stmt": 0, "key": 0, "comp": 3, "side": "right", "t": 3, "v": 1}),
    );
    assert_eq!(r.status, 422);
    assert!(r.body_json()["error"].as_str().unwrap().contains("has no channel #3"));
}

/// A scene with a lattice node loads in the editor (the node types of `inbetween eval`), and
/// `/api/cages` gives the lattice's cage at every frame, in the object's space, as the
/// evaluator computes it — from the glTF request's evaluation or its own.
#[test]
fn lattice_cages_through_the_api() {
    let d = project("cages");
    let a = app(&d);
    let text = "frames 1..5\nnode s = icosphere(radius: 1, detail: 1)\n\
                node lat = lattice(s, \"bernstein\", \"2x2x2\", min: (-1, -1, -1), max: (1, 1, 1), p_1_1_1: (0, frame, 0))\n\
                object blob { geometry lat }\n";
    let r = a.handle(&post("/api/scene", &json!({"path": "lat.inb", "text": text}))).body_json();
    assert_eq!(r["ok"], true, "{r}");
    let body = json!({"path": "lat.inb", "text": text});
    let fresh = a.handle(&post("/api/cages", &body)).body_json();
    assert_eq!(a.handle(&post("/api/gltf", &body)).status, 200);
    let cached = a.handle(&post("/api/cages", &body)).body_json();
    assert_eq!(fresh, cached);
    assert_eq!(fresh["frames"], json!([1.0, 2.0, 3.0, 4.0, 5.0]));
    let c = &fresh["cages"][0];
    assert_eq!((c["name"].as_str(), c["object"].as_str()), (Some("blob.lat"), Some("blob")));
    assert_eq!(c["edges"].as_array().unwrap().len(), 24);
    for f in 0..5 {
        let p: Vec<f64> =
            c["points"][f].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(p.len(), 24);
        // Corner (1, 1, 1) is point 7, raised by the frame number.
        assert_eq!(p[21..24], [1.0, 1.0 + (f + 1) as f64, 1.0]);
        assert_eq!(p[0..3], [-1.0, -1.0, -1.0]);
    }
    assert_eq!(a.handle(&get("/api/cages")).status, 405);
    // A control point moved through the edit API: its offset written, the cage moved; an
    // animated offset and a bad displacement refused.
    let edit = |point: usize, delta: Value| {
        let e = json!({"op": "lattice_point", "node": "blob.lat", "point": point, "delta": delta});
        a.handle(&post("/api/scene/edit", &json!({"path": "lat.inb", "text": text, "edit": e})))
    };
    let r = edit(4, json!([0.5, 0, -0.25])).body_json();
    let moved = r["text"].as_str().unwrap();
    assert_eq!(moved, text.replace("(0, frame, 0))", "(0, frame, 0), p_0_0_1: (0.5, 0, -0.25))"));
    let c = a.handle(&post("/api/cages", &json!({"path": "lat.inb", "text": moved}))).body_json();
    let p4: Vec<f64> = c["cages"][0]["points"][0].as_array().unwrap()[12..15]
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(p4, [-0.5, -1.0, 0.75]);
    let r = edit(7, json!([1, 0, 0]));
    assert_eq!(r.status, 422);
    assert!(r.body_json()["error"].as_str().unwrap().contains("not a constant vector"));
    assert_eq!(edit(0, json!([1, 0])).status, 400);
    assert_eq!(edit(8, json!([1, 0, 0])).status, 422);
}
