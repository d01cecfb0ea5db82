use std::path::Path;

use geom::Mesh;

use crate::{Error, Limits};

/// A mesh file format, from a file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront `.obj`.
    Obj,
    /// Stanford `.ply`.
    Ply,
    /// `.stl`.
    Stl,
    /// glTF 2.0, `.gltf` (JSON) or `.glb` (binary); read only here.
    Gltf,
}

impl MeshFormat {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<MeshFormat, Error> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        Ok(match ext.as_str() {
            "obj" => MeshFormat::Obj,
            "ply" => MeshFormat::Ply,
            "stl" => MeshFormat::Stl,
            "gltf" | "glb" => MeshFormat::Gltf,
            _ => {
                return Err(Error::new(
                    path,
                    format!("unknown mesh format '.{ext}'; use .obj, .ply, .stl, .gltf or .glb"),
                ));
            }
        })
    }
}

/// Reads a mesh, choosing the format by extension, with the default [`Limits`].
pub fn read_mesh(path: &Path) -> Result<Mesh, Error> {
    read_mesh_with(path, &Limits::DEFAULT)
}

/// Reads a mesh, choosing the format by extension.
pub fn read_mesh_with(path: &Path, limits: &Limits) -> Result<Mesh, Error> {
    match MeshFormat::from_path(path)? {
        MeshFormat::Obj => crate::obj::read(path, limits),
        MeshFormat::Ply => crate::ply::read(path, limits),
        MeshFormat::Stl => crate::stl::read(path, limits),
        MeshFormat::Gltf => crate::gltf::read(path, limits),
    }
}

/// Writes a mesh, choosing the format by extension: `.obj`, `.ply` (binary when `binary`),
/// `.stl` (binary when `binary`). Atomic: see [`crate::write_atomic`].
pub fn write_mesh(path: &Path, mesh: &Mesh, binary: bool) -> Result<(), Error> {
    match MeshFormat::from_path(path)? {
        MeshFormat::Obj => crate::obj::write(path, mesh),
        MeshFormat::Ply => crate::ply::write(path, mesh, binary),
        MeshFormat::Stl => crate::stl::write(path, mesh, binary),
        MeshFormat::Gltf => Err(Error::new(
            path,
            "writing glTF meshes is done by the export crate (inbetween mesh convert handles .glb)",
        )),
    }
}
