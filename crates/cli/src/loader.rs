//! The file-system asset loader the scene commands give the scene crate.

use std::path::{Path, PathBuf};

use scene::{AssetLoader, LoadError};

/// Loads a scene's assets (texts, meshes, images) relative to the scene's folder.
pub(crate) struct FsLoader {
    /// The folder relative paths start from.
    pub(crate) base: PathBuf,
}

impl FsLoader {
    fn path(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() { p.to_path_buf() } else { self.base.join(p) }
    }
}

impl AssetLoader for FsLoader {
    fn load_text(&self, path: &str) -> Result<String, LoadError> {
        std::fs::read_to_string(self.path(path))
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_mesh(&self, path: &str) -> Result<geom::Mesh, LoadError> {
        inbetween_io::read_mesh(&self.path(path))
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_image(&self, path: &str) -> Result<geom::Raster, LoadError> {
        inbetween_io::image::read(&self.path(path), &inbetween_io::Limits::default())
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
}
