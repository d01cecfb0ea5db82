//! The file-system asset loader the scene commands give the scene crate.
//!
//! A scene may come from anywhere, so it may read only files inside its asset root: the scene's
//! own folder, or the folder named by `INBETWEEN_ASSET_ROOT` (for projects that keep assets
//! beside the scenes' folder). Absolute paths, `..` that climbs out and symbolic links that
//! point out are refused before anything is opened.

use std::path::{Component, Path, PathBuf};

use scene::{AssetLoader, LoadError};

/// The environment variable that widens the asset root.
pub(crate) const ASSET_ROOT_VAR: &str = "INBETWEEN_ASSET_ROOT";

/// Loads a scene's assets (texts, meshes, images) relative to the scene's folder.
pub(crate) struct FsLoader {
    /// The folder relative paths start from.
    pub(crate) base: PathBuf,
}

impl FsLoader {
    /// The file `p` names, when it lies inside the asset root.
    fn path(&self, p: &str) -> Result<PathBuf, LoadError> {
        let refuse = |why: &str| LoadError { path: p.into(), reason: why.into() };
        let rel = Path::new(p);
        if rel.is_absolute() || rel.components().any(|c| matches!(c, Component::Prefix(_))) {
            return Err(refuse("absolute paths are not read: name assets relative to the scene"));
        }
        let base = if self.base.as_os_str().is_empty() { Path::new(".") } else { &self.base };
        let root = match std::env::var_os(ASSET_ROOT_VAR) {
            Some(r) if !r.is_empty() => PathBuf::from(r),
            _ => base.to_path_buf(),
        };
        let root = root.canonicalize().map_err(|e| {
            refuse(&format!("the asset root {} cannot be opened: {e}", root.display()))
        })?;
        let outside = || {
            refuse(&format!(
                "the file is outside the scene's asset folder {} (set {ASSET_ROOT_VAR} to a \
                 folder that holds both to allow it)",
                root.display()
            ))
        };
        // First lexically (`..` folded), so that a path that climbs out is refused whether or
        // not the file exists; then canonically, which also resolves symbolic links.
        let mut lexical = base.canonicalize().map_err(|e| refuse(&e.to_string()))?;
        for c in rel.components() {
            match c {
                Component::ParentDir => {
                    lexical.pop();
                }
                Component::Normal(n) => lexical.push(n),
                _ => {}
            }
        }
        if !lexical.starts_with(&root) {
            return Err(outside());
        }
        let canon = lexical.canonicalize().map_err(|e| refuse(&e.to_string()))?;
        if !canon.starts_with(&root) {
            return Err(outside());
        }
        Ok(canon)
    }
}

impl AssetLoader for FsLoader {
    fn load_text(&self, path: &str) -> Result<String, LoadError> {
        std::fs::read_to_string(self.path(path)?)
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_mesh(&self, path: &str) -> Result<geom::Mesh, LoadError> {
        inbetween_io::read_mesh(&self.path(path)?)
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
    fn load_image(&self, path: &str) -> Result<geom::Raster, LoadError> {
        inbetween_io::image::read(&self.path(path)?, &inbetween_io::Limits::default())
            .map_err(|e| LoadError { path: path.into(), reason: e.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assets_stay_inside_the_scene_folder() {
        let d = std::env::temp_dir().join(format!("inbetween-loader-{}", std::process::id()));
        let scene = d.join("scene");
        std::fs::create_dir_all(scene.join("sub")).unwrap();
        std::fs::write(d.join("secret.txt"), "s").unwrap();
        std::fs::write(scene.join("sub/ok.txt"), "ok").unwrap();
        let l = FsLoader { base: scene.clone() };
        assert_eq!(l.load_text("sub/ok.txt").unwrap(), "ok");
        assert_eq!(l.load_text("sub/../sub/ok.txt").unwrap(), "ok");
        for bad in ["../secret.txt", "sub/../../secret.txt"] {
            let e = l.load_text(bad).unwrap_err();
            assert!(e.reason.contains("outside the scene's asset folder"), "{bad}: {e}");
        }
        let abs = d.join("secret.txt");
        let e = l.load_text(abs.to_str().unwrap()).unwrap_err();
        assert!(e.reason.contains("absolute"), "{e}");
        #[cfg(unix)]
        {
            let link = scene.join("link.txt");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(d.join("secret.txt"), &link).unwrap();
            let e = l.load_text("link.txt").unwrap_err();
            assert!(e.reason.contains("outside"), "symlink escape: {e}");
        }
        let e = l.load_text("sub/missing.txt").unwrap_err();
        assert!(!e.reason.contains("outside"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
