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
    let doc = ::gltf::Gltf::from_slice(&bytes)
        .map_err(|e| Error::new(path, format!("not a valid glTF/GLB file: {e}")))?;
    let base = path.parent();
    let buffers = ::gltf::import_buffers(&doc.document, base, doc.blob.clone())
        .map_err(|e| Error::new(path, format!("cannot load the buffers: {e}")))?;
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
    let doc = ::gltf::Gltf::from_slice(&bytes)
        .map_err(|e| Error::new(path, format!("not a valid glTF/GLB file: {e}")))?;
    let buffers = ::gltf::import_buffers(&doc.document, path.parent(), doc.blob.clone())
        .map_err(|e| Error::new(path, format!("cannot load the buffers: {e}")))?;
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
