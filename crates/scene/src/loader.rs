//! Assets reach the scene through [`AssetLoader`]: the scene and script crates never touch
//! the file system; the command-line tool implements the trait with real files.

use std::collections::HashMap;
use std::fmt;

use geom::{Mesh, Raster};

/// Why an asset could not be loaded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoadError {
    /// The path that was asked for.
    pub path: String,
    /// What went wrong.
    pub reason: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot load `{}`: {}", self.path, self.reason)
    }
}

impl std::error::Error for LoadError {}

/// Loads the assets a scene names (relative paths are the loader's business).
pub trait AssetLoader: Sync {
    /// The text of a file (CSV data, included scripts).
    fn load_text(&self, path: &str) -> Result<String, LoadError>;
    /// A mesh.
    fn load_mesh(&self, path: &str) -> Result<Mesh, LoadError>;
    /// An image.
    fn load_image(&self, path: &str) -> Result<Raster, LoadError>;
}

/// A loader that has no assets: every request fails.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoAssets;

impl AssetLoader for NoAssets {
    fn load_text(&self, path: &str) -> Result<String, LoadError> {
        Err(LoadError { path: path.into(), reason: "no asset loader was given".into() })
    }
    fn load_mesh(&self, path: &str) -> Result<Mesh, LoadError> {
        Err(LoadError { path: path.into(), reason: "no asset loader was given".into() })
    }
    fn load_image(&self, path: &str) -> Result<Raster, LoadError> {
        Err(LoadError { path: path.into(), reason: "no asset loader was given".into() })
    }
}

/// Assets held in memory, by path: for tests and for embedding scenes.
#[derive(Clone, Debug, Default)]
pub struct MemoryAssets {
    /// Text files.
    pub texts: HashMap<String, String>,
    /// Meshes.
    pub meshes: HashMap<String, Mesh>,
    /// Images.
    pub images: HashMap<String, Raster>,
}

impl MemoryAssets {
    /// No assets yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a text file.
    pub fn with_text(mut self, path: &str, text: &str) -> Self {
        self.texts.insert(path.into(), text.into());
        self
    }
}

fn missing(path: &str) -> LoadError {
    LoadError { path: path.into(), reason: "no such asset".into() }
}

impl AssetLoader for MemoryAssets {
    fn load_text(&self, path: &str) -> Result<String, LoadError> {
        self.texts.get(path).cloned().ok_or_else(|| missing(path))
    }
    fn load_mesh(&self, path: &str) -> Result<Mesh, LoadError> {
        self.meshes.get(path).cloned().ok_or_else(|| missing(path))
    }
    fn load_image(&self, path: &str) -> Result<Raster, LoadError> {
        self.images.get(path).cloned().ok_or_else(|| missing(path))
    }
}
