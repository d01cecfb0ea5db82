//! glTF 2.0 and GLB mesh reading (through the `gltf` crate).
//!
//! Every triangle primitive (modes `TRIANGLES`, `TRIANGLE_STRIP`, `TRIANGLE_FAN`) of every mesh
//! instanced by the default scene (or the first scene, or every node when there is none) is
//! read, with the node's world transform applied, and merged into one [`Mesh`]. Primitives'
//! vertices are kept as they are (no welding): a glTF split into primitives stays split.

use std::path::Path;

use geom::{DMat4, DVec3, Mesh};

use crate::{Error, Limits};

/// Reads a `.gltf` (with external or embedded buffers) or `.glb` file into one mesh.
pub fn read(path: &Path, limits: &Limits) -> Result<Mesh, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    parse(path, &bytes, limits)
}

/// Parses glTF/GLB `bytes` (named `path` in errors; external buffers are looked up next to
/// `path`) into one mesh. See [`read`].
pub fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh, Error> {
    let (doc, buffers) = open(path, bytes, limits)?;
    let document = doc.document;
    let mut positions: Vec<DVec3> = Vec::new();
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let visit = |node: ::gltf::Node<'_>,
                 world: DMat4,
                 positions: &mut Vec<DVec3>,
                 tris: &mut Vec<[u32; 3]>|
     -> Result<(), Error> {
        let Some(mesh) = node.mesh() else { return Ok(()) };
        for (pi, prim) in mesh.primitives().enumerate() {
            use ::gltf::mesh::Mode;
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let pos: Vec<[f32; 3]> = reader
                .read_positions()
                .ok_or_else(|| {
                    Error::new(
                        path,
                        format!("mesh {} primitive {pi} has no POSITION attribute", mesh.index()),
                    )
                })?
                .collect();
            if (positions.len() + pos.len()) as u64 > limits.max_vertices {
                return Err(Error::new(path, "more vertices than the limit"));
            }
            let base = positions.len() as u32;
            let n = pos.len() as u32;
            positions.extend(pos.iter().map(|p| {
                world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            }));
            let idx: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n).collect(),
            };
            if let Some(&bad) = idx.iter().find(|&&i| i >= n) {
                return Err(Error::new(
                    path,
                    format!(
                        "mesh {} primitive {pi}: index {bad} is out of range ({n} vertices)",
                        mesh.index()
                    ),
                ));
            }
            let flip = world.determinant() < 0.0;
            let mut push = |a: u32, b: u32, c: u32| {
                if a != b && b != c && a != c {
                    let t = if flip { [a, c, b] } else { [a, b, c] };
                    tris.push(t.map(|i| i + base));
                }
            };
            match mode {
                Mode::Triangles => idx.chunks_exact(3).for_each(|t| push(t[0], t[1], t[2])),
                Mode::TriangleStrip => {
                    for i in 2..idx.len() {
                        if i % 2 == 0 {
                            push(idx[i - 2], idx[i - 1], idx[i])
                        } else {
                            push(idx[i - 1], idx[i - 2], idx[i])
                        }
                    }
                }
                _ => (2..idx.len()).for_each(|i| push(idx[0], idx[i - 1], idx[i])),
            }
        }
        Ok(())
    };
    fn walk(
        node: ::gltf::Node<'_>,
        parent: DMat4,
        depth: usize,
        f: &mut dyn FnMut(::gltf::Node<'_>, DMat4) -> Result<(), Error>,
    ) -> Result<(), Error> {
        if depth > 256 {
            return Ok(());
        }
        let local =
            DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(|v| v as f64)));
        let world = parent * local;
        f(node.clone(), world)?;
        for child in node.children() {
            walk(child, world, depth + 1, f)?;
        }
        Ok(())
    }
    let mut cb = |n: ::gltf::Node<'_>, w: DMat4| visit(n, w, &mut positions, &mut tris);
    let scene = document.default_scene().or_else(|| document.scenes().next());
    match scene {
        Some(s) => {
            for n in s.nodes() {
                walk(n, DMat4::IDENTITY, 0, &mut cb)?;
            }
        }
        None => {
            for n in document.nodes() {
                cb(n, DMat4::IDENTITY)?;
            }
        }
    }
    if tris.is_empty() {
        return Err(Error::new(path, "the file holds no triangle meshes"));
    }
    for (i, p) in positions.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::new(path, format!("vertex {i} has a NaN or infinite coordinate")));
        }
    }
    Mesh::from_triangles(positions, &tris).map_err(|e| Error::new(path, e.to_string()))
}

/// Parses the document and loads its buffers safely: the node hierarchy must be a forest (no
/// node with two parents, no cycle: a hostile file could otherwise make the walk exponential),
/// and an external buffer must be a relative path inside the file's folder (no scheme, no
/// absolute path, no `..` segment, even percent-encoded), no larger than the file-size limit;
/// `data:` URIs and the GLB binary chunk are read as usual.
fn open(
    path: &Path,
    bytes: &[u8],
    limits: &Limits,
) -> Result<(::gltf::Gltf, Vec<::gltf::buffer::Data>), Error> {
    precheck_accessor_refs(path, bytes)?;
    let doc = ::gltf::Gltf::from_slice(bytes)
        .map_err(|e| Error::new(path, format!("not a valid glTF/GLB file: {e}")))?;
    let nodes = doc.document.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; nodes];
    for n in doc.document.nodes() {
        for c in n.children() {
            if let Some(p) = parent[c.index()].replace(n.index()) {
                return Err(Error::new(
                    path,
                    format!(
                        "node {} has two parents ({p} and {}): the node hierarchy must be a tree",
                        c.index(),
                        n.index()
                    ),
                ));
            }
        }
    }
    for start in 0..nodes {
        let (mut at, mut steps) = (start, 0);
        while let Some(p) = parent[at] {
            at = p;
            steps += 1;
            if steps > nodes {
                return Err(Error::new(
                    path,
                    format!("node {start} is its own ancestor: the node hierarchy has a cycle"),
                ));
            }
        }
    }
    let mut total: u64 = 0;
    for b in doc.document.buffers() {
        total = total.saturating_add(b.length() as u64);
        if let ::gltf::buffer::Source::Uri(uri) = b.source() {
            if uri.starts_with("data:") {
                continue;
            }
            let decoded = percent_decode(uri);
            let bad = decoded.contains(':')
                || decoded.starts_with('/')
                || decoded.starts_with('\\')
                || decoded.split(['/', '\\']).any(|seg| seg == "..");
            if bad {
                return Err(Error::new(
                    path,
                    format!(
                        "buffer {}: the URI \"{uri}\" leaves the file's folder (only relative paths \
                         inside it and data: URIs are read)",
                        b.index()
                    ),
                ));
            }
            let file = path.parent().unwrap_or(Path::new(".")).join(&decoded);
            let len = std::fs::metadata(&file).map(|m| m.len()).map_err(|e| {
                Error::new(
                    path,
                    format!("buffer {}: cannot read {}: {e}", b.index(), file.display()),
                )
            })?;
            if len > limits.max_file_bytes {
                return Err(Error::new(
                    path,
                    format!(
                        "buffer {}: {} is larger than the file-size limit",
                        b.index(),
                        file.display()
                    ),
                ));
            }
        }
    }
    if total > limits.max_file_bytes {
        return Err(Error::new(path, "the buffers are larger than the file-size limit"));
    }
    let buffers = ::gltf::import_buffers(&doc.document, path.parent(), doc.blob.clone())
        .map_err(|e| Error::new(path, format!("cannot load the buffers: {e}")))?;
    for v in doc.document.views() {
        let have = buffers.get(v.buffer().index()).map_or(0, |d| d.0.len());
        if v.offset().saturating_add(v.length()) > have {
            return Err(Error::new(
                path,
                format!(
                    "buffer view {}: bytes {}..{} lie outside buffer {} ({have} bytes)",
                    v.index(),
                    v.offset(),
                    v.offset().saturating_add(v.length()),
                    v.buffer().index()
                ),
            ));
        }
    }
    for a in doc.document.accessors() {
        let Some(v) = a.view() else { continue };
        if a.count() == 0 {
            continue;
        }
        let size = a.size();
        let stride = v.stride().unwrap_or(size);
        let end = (a.count() - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(size))
            .and_then(|x| x.checked_add(a.offset()));
        if end.is_none_or(|e| e > v.length()) {
            return Err(Error::new(
                path,
                format!(
                    "accessor {}: {} elements of {size} bytes (stride {stride}) overrun buffer \
                     view {} ({} bytes)",
                    a.index(),
                    a.count(),
                    v.index(),
                    v.length()
                ),
            ));
        }
    }
    Ok((doc, buffers))
}

/// The JSON of a `.gltf` or of a GLB's first chunk, when it can be found.
fn json_part(bytes: &[u8]) -> Option<&[u8]> {
    if bytes.starts_with(b"glTF") {
        let len = u32::from_le_bytes(bytes.get(12..16)?.try_into().ok()?) as usize;
        (bytes.get(16..20)? == b"JSON").then_some(())?;
        bytes.get(20..20usize.checked_add(len)?)
    } else {
        Some(bytes)
    }
}

/// Refuses a GLB whose header or chunk lengths do not fit the file: `gltf` 1.4 subtracts the
/// header size from the declared length unchecked (an overflow the `gltf` fuzz target found).
fn check_glb_header(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let word = |at: usize| {
        bytes.get(at..at + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as u64)
    };
    let bad = |why: String| Err(Error::new(path, format!("not a valid GLB file: {why}")));
    let (Some(length), Some(chunk)) = (word(8), word(12)) else {
        return bad(format!("{} bytes is shorter than the 20-byte GLB header", bytes.len()));
    };
    if length < 20 || length > bytes.len() as u64 {
        return bad(format!(
            "the header says {length} bytes, the file has {} (at least 20 are needed)",
            bytes.len()
        ));
    }
    if chunk > length - 20 {
        return bad(format!("the JSON chunk says {chunk} bytes, only {} follow", length - 20));
    }
    Ok(())
}

/// Refuses a primitive attribute, index or morph-target accessor number beyond the accessor
/// list. `gltf-json` 1.4 validates the `POSITION` accessor by indexing the list unchecked and
/// panics on such a file (found by the `gltf` fuzz target), so the check runs before it.
fn precheck_accessor_refs(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    check_glb_header(path, bytes)?;
    let Some(json) = json_part(bytes) else { return Ok(()) };
    // serde_json skips invalid UTF-8 inside ignored fields when it fills gltf's structs, but
    // not when it builds a `Value`: read the text lossily so such a file is checked too (the
    // third gltf fuzz finding). Not JSON at all: the glTF parser gives the better message.
    let parsed = serde_json::from_slice::<serde_json::Value>(json)
        .or_else(|_| serde_json::from_str(&String::from_utf8_lossy(json)));
    let Ok(v) = parsed else { return Ok(()) };
    let n = v.get("accessors").and_then(|a| a.as_array()).map_or(0, Vec::len) as u64;
    let meshes = v.get("meshes").and_then(|m| m.as_array()).map_or(&[][..], Vec::as_slice);
    for (mi, m) in meshes.iter().enumerate() {
        let prims = m.get("primitives").and_then(|p| p.as_array()).map_or(&[][..], Vec::as_slice);
        for (pi, p) in prims.iter().enumerate() {
            let mut refs: Vec<(String, &serde_json::Value)> = Vec::new();
            if let Some(a) = p.get("attributes").and_then(|a| a.as_object()) {
                refs.extend(a.iter().map(|(k, x)| (format!("attribute {k}"), x)));
            }
            if let Some(i) = p.get("indices") {
                refs.push(("indices".into(), i));
            }
            let targets =
                p.get("targets").and_then(|t| t.as_array()).map_or(&[][..], Vec::as_slice);
            for (ti, t) in targets.iter().enumerate() {
                if let Some(a) = t.as_object() {
                    refs.extend(a.iter().map(|(k, x)| (format!("target {ti} {k}"), x)));
                }
            }
            for (what, x) in refs {
                if let Some(i) = x.as_u64()
                    && i >= n
                {
                    return Err(Error::new(
                        path,
                        format!(
                            "mesh {mi} primitive {pi}: {what} refers to accessor {i}, but there \
                             are {n} accessors"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// `%XX` escapes decoded (invalid escapes kept as written).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push(h * 16 + l);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn hex(c: u8) -> Option<u8> {
    (c as char).to_digit(16).map(|d| d as u8)
}

/// A mesh with morph targets read from glTF: the base, and each target as absolute positions.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphTargets {
    /// The base mesh (the node's world transform applied).
    pub base: Mesh,
    /// One name per target: `mesh.extras.targetNames`, else `target_<i>`.
    pub names: Vec<String>,
    /// One list of absolute positions per target, aligned with `base.positions`.
    pub targets: Vec<Vec<DVec3>>,
    /// The mesh's default weights (zeros when absent).
    pub weights: Vec<f64>,
}

/// Reads the first mesh that has morph targets (in node order) with its targets. All its
/// triangle primitives must have the same number of targets.
pub fn read_morph_targets(path: &Path, limits: &Limits) -> Result<MorphTargets, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    let (doc, buffers) = open(path, &bytes, limits)?;
    // World transforms of the nodes that instance each mesh.
    let mut world_of_mesh: Vec<Option<DMat4>> = vec![None; doc.document.meshes().len()];
    fn walk(node: ::gltf::Node<'_>, parent: DMat4, depth: usize, out: &mut Vec<Option<DMat4>>) {
        if depth > 256 {
            return;
        }
        let local =
            DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(|v| v as f64)));
        let world = parent * local;
        if let Some(m) = node.mesh() {
            out[m.index()].get_or_insert(world);
        }
        for c in node.children() {
            walk(c, world, depth + 1, out);
        }
    }
    for scene in doc.document.scenes() {
        for n in scene.nodes() {
            walk(n, DMat4::IDENTITY, 0, &mut world_of_mesh);
        }
    }
    let Some(mesh) =
        doc.document.meshes().find(|m| m.primitives().any(|p| p.morph_targets().len() > 0))
    else {
        return Err(Error::new(path, "no mesh in the file has morph targets"));
    };
    let world = world_of_mesh[mesh.index()].unwrap_or(DMat4::IDENTITY);
    let n_targets = mesh.primitives().map(|p| p.morph_targets().len()).max().unwrap_or(0);
    let mut positions: Vec<DVec3> = Vec::new();
    let mut targets: Vec<Vec<DVec3>> = vec![Vec::new(); n_targets];
    let mut tris: Vec<[u32; 3]> = Vec::new();
    for (pi, prim) in mesh.primitives().enumerate() {
        if prim.mode() != ::gltf::mesh::Mode::Triangles {
            continue;
        }
        if prim.morph_targets().len() != n_targets {
            return Err(Error::new(
                path,
                format!(
                    "mesh {} primitive {pi} has {} morph targets, another primitive has {n_targets}",
                    mesh.index(),
                    prim.morph_targets().len()
                ),
            ));
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let pos: Vec<DVec3> = reader
            .read_positions()
            .ok_or_else(|| {
                Error::new(path, format!("mesh {} primitive {pi} has no POSITION", mesh.index()))
            })?
            .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        let n = pos.len() as u32;
        let base = positions.len() as u32;
        for (ti, (disp, _, _)) in reader.read_morph_targets().enumerate() {
            let d: Vec<DVec3> = match disp {
                Some(it) => it.map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect(),
                None => vec![DVec3::ZERO; pos.len()],
            };
            if d.len() != pos.len() {
                return Err(Error::new(
                    path,
                    format!(
                        "morph target {ti} of primitive {pi} has {} positions, the primitive {}",
                        d.len(),
                        pos.len()
                    ),
                ));
            }
            targets[ti].extend(pos.iter().zip(&d).map(|(p, d)| world.transform_point3(*p + *d)));
        }
        positions.extend(pos.iter().map(|p| world.transform_point3(*p)));
        let idx: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n).collect(),
        };
        if let Some(&bad) = idx.iter().find(|&&i| i >= n) {
            return Err(Error::new(
                path,
                format!("primitive {pi}: index {bad} is out of range ({n} vertices)"),
            ));
        }
        let flip = world.determinant() < 0.0;
        for t in idx.chunks_exact(3) {
            let t = if flip { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] };
            tris.push(t.map(|i| i + base));
        }
    }
    let names = mesh
        .extras()
        .as_ref()
        .and_then(|raw| {
            #[derive(serde::Deserialize)]
            struct Extras {
                #[serde(rename = "targetNames")]
                target_names: Option<Vec<String>>,
            }
            serde_json::from_str::<Extras>(raw.get()).ok().and_then(|e| e.target_names)
        })
        .filter(|n| n.len() == n_targets)
        .unwrap_or_else(|| (0..n_targets).map(|i| format!("target_{i}")).collect());
    let mut weights: Vec<f64> =
        mesh.weights().map(|w| w.iter().map(|&x| x as f64).collect()).unwrap_or_default();
    weights.resize(n_targets, 0.0);
    let base =
        Mesh::from_triangles(positions, &tris).map_err(|e| Error::new(path, e.to_string()))?;
    for (ti, t) in targets.iter().enumerate() {
        if let Some(v) = t.iter().position(|p| !p.is_finite()) {
            return Err(Error::new(
                path,
                format!("morph target {ti}: vertex {v} is NaN or infinite"),
            ));
        }
    }
    Ok(MorphTargets { base, names, targets, weights })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: &str = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";

    /// A one-triangle glTF whose buffer is `uri`, with `nodes` as the node list.
    fn doc(uri: &str, nodes: &str) -> String {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": {nodes},
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
              "min": [0, 0, 0], "max": [1, 1, 0]}}],
            "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
            "buffers": [{{"byteLength": 36, "uri": "{uri}"}}]}}"#
        )
    }

    fn parse_str(s: &str) -> Result<Mesh, Error> {
        let dir = std::env::temp_dir().join(format!("inbetween-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        parse(&dir.join("t.gltf"), s.as_bytes(), &Limits::DEFAULT)
    }

    #[test]
    fn embedded_buffer_reads() {
        let m = parse_str(&doc(
            &format!("data:application/octet-stream;base64,{TRI}"),
            r#"[{"mesh": 0}]"#,
        ))
        .unwrap();
        assert_eq!(m.positions.len(), 3);
        assert_eq!(m.positions[1], DVec3::X);
    }

    #[test]
    fn buffers_outside_the_folder_are_refused() {
        for uri in [
            "../secret.bin",
            "a/../../secret.bin",
            "%2e%2e/secret.bin",
            "..%5csecret.bin",
            "/etc/passwd",
            "\\\\\\\\server\\\\share.bin",
            "file:///etc/passwd",
            "C:/Windows/x.bin",
        ] {
            let e = parse_str(&doc(uri, r#"[{"mesh": 0}]"#)).unwrap_err();
            assert!(e.to_string().contains("leaves the file's folder"), "{uri}: {e}");
        }
        let e = parse_str(&doc("missing.bin", r#"[{"mesh": 0}]"#)).unwrap_err();
        assert!(e.to_string().contains("buffer 0: cannot read"), "{e}");
    }

    #[test]
    fn node_cycles_and_shared_children_are_refused() {
        let data = format!("data:application/octet-stream;base64,{TRI}");
        // Each node the child of the other: a cycle that would make the walk endless.
        let e = parse_str(&doc(&data, r#"[{"mesh": 0, "children": [1]}, {"children": [0]}]"#))
            .unwrap_err();
        assert!(e.to_string().contains("cycle") || e.to_string().contains("two parents"), "{e}");
        // A node listed twice as a child: exponential fan-out.
        let e = parse_str(&doc(&data, r#"[{"children": [1, 1]}, {"mesh": 0}]"#));
        assert!(e.is_err());
    }

    #[test]
    fn accessors_that_overrun_their_view_are_refused() {
        let data = format!("data:application/octet-stream;base64,{TRI}");
        let e =
            parse_str(&doc(&data, r#"[{"mesh": 0}]"#).replace("\"count\": 3", "\"count\": 300"))
                .unwrap_err();
        assert!(e.to_string().contains("accessor 0: 300 elements"), "{e}");
    }

    /// The `gltf` fuzz target's first finding: POSITION names an accessor that does not exist
    /// (`gltf-json` panicked indexing its accessor list).
    #[test]
    fn fuzz_regression_position_accessor_out_of_range() {
        let data = format!("data:application/octet-stream;base64,{TRI}");
        let text = doc(&data, r#"[{"mesh": 0}]"#).replace("\"accessors\"", "\"aclessors\"");
        let e = parse_str(&text).unwrap_err();
        assert!(e.to_string().contains("refers to accessor 0, but there are 0"), "{e}");
        // The same JSON inside a GLB.
        let mut glb = b"glTF".to_vec();
        let mut json = text.into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        glb.extend(2u32.to_le_bytes());
        glb.extend((20 + json.len() as u32).to_le_bytes());
        glb.extend((json.len() as u32).to_le_bytes());
        glb.extend(b"JSON");
        glb.extend(&json);
        let dir = std::env::temp_dir();
        let e = parse(&dir.join("t.glb"), &glb, &Limits::DEFAULT).unwrap_err();
        assert!(e.to_string().contains("refers to accessor 0"), "{e}");
    }

    /// The `gltf` fuzz target's second finding: a GLB header whose length is below the header
    /// size (`gltf` subtracted unchecked).
    #[test]
    fn fuzz_regression_glb_length_below_header() {
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(64u32.to_le_bytes());
        glb.extend([0u8; 7]);
        let e = parse(Path::new("x.glb"), &glb, &Limits::DEFAULT).unwrap_err();
        assert!(e.to_string().contains("not a valid GLB file"), "{e}");
        let mut short = b"glTF".to_vec();
        short.extend(2u32.to_le_bytes());
        short.extend(4u32.to_le_bytes());
        short.extend([0u8; 12]);
        let e = parse(Path::new("x.glb"), &short, &Limits::DEFAULT).unwrap_err();
        assert!(e.to_string().contains("at least 20"), "{e}");
    }

    /// The third `gltf` finding: the same out-of-range POSITION with invalid UTF-8 in an
    /// unknown field, which a strict `Value` parse refused (so the check was skipped).
    #[test]
    fn fuzz_regression_invalid_utf8_in_ignored_field() {
        let data = format!("data:application/octet-stream;base64,{TRI}");
        let mut bytes =
            doc(&data, r#"[{"mesh": 0}]"#).replace("\"accessors\"", "\"accesso)s\"").into_bytes();
        let at = bytes.windows(4).position(|w| w == b"\"bufferView\"".get(..4).unwrap()).unwrap();
        bytes.splice(at + 1..at + 1, [0xff, 0xfe]);
        let dir = std::env::temp_dir();
        let e = parse(&dir.join("t.gltf"), &bytes, &Limits::DEFAULT).unwrap_err();
        assert!(e.to_string().contains("refers to accessor 0"), "{e}");
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%2Fb%zz%4"), "a/b%zz%4");
        assert_eq!(percent_decode("%2e%2E"), "..");
    }
}
