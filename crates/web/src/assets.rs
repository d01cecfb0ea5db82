//! The editor's web assets, embedded in the binary: plain ES modules (no bundler), a style
//! sheet and the vendored three.js (MIT, see `assets/vendor/README.txt`).
//!
//! The three.js add-ons import the bare name `'three'`, which browsers resolve only through an
//! import map — an inline script, which the content security policy forbids. The add-ons are
//! therefore served with that one import rewritten to the vendored module's URL; the files in
//! the repository stay exactly as published.

use std::borrow::Cow;
use std::sync::OnceLock;

/// `(URL path, content type, bytes)` of every asset.
const ASSETS: &[(&str, &str, &[u8])] = &[
    ("index.html", "text/html; charset=utf-8", include_bytes!("../assets/index.html")),
    ("assets/style.css", "text/css; charset=utf-8", include_bytes!("../assets/style.css")),
    ("assets/app.js", JS, include_bytes!("../assets/app.js")),
    ("assets/api.js", JS, include_bytes!("../assets/api.js")),
    ("assets/curves.js", JS, include_bytes!("../assets/curves.js")),
    ("assets/script.js", JS, include_bytes!("../assets/script.js")),
    ("assets/preview.js", JS, include_bytes!("../assets/preview.js")),
    ("assets/morph.js", JS, include_bytes!("../assets/morph.js")),
    (
        "assets/vendor/three.module.min.js",
        JS,
        include_bytes!("../assets/vendor/three.module.min.js"),
    ),
    ("assets/vendor/three.core.min.js", JS, include_bytes!("../assets/vendor/three.core.min.js")),
    (
        "assets/vendor/addons/loaders/GLTFLoader.js",
        JS,
        include_bytes!("../assets/vendor/addons/loaders/GLTFLoader.js"),
    ),
    (
        "assets/vendor/addons/controls/OrbitControls.js",
        JS,
        include_bytes!("../assets/vendor/addons/controls/OrbitControls.js"),
    ),
    (
        "assets/vendor/addons/utils/BufferGeometryUtils.js",
        JS,
        include_bytes!("../assets/vendor/addons/utils/BufferGeometryUtils.js"),
    ),
    (
        "assets/vendor/LICENSE-three",
        "text/plain; charset=utf-8",
        include_bytes!("../assets/vendor/LICENSE-three"),
    ),
    ("favicon.ico", "image/x-icon", b""),
];

const JS: &str = "text/javascript; charset=utf-8";

/// The URL the add-ons' `'three'` import is rewritten to.
pub const THREE_URL: &str = "/assets/vendor/three.module.min.js";

fn rewritten(index: usize) -> &'static [u8] {
    static CACHE: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    let all = CACHE.get_or_init(|| {
        ASSETS
            .iter()
            .map(|a| {
                if a.0.starts_with("assets/vendor/addons/") {
                    let text = String::from_utf8_lossy(a.2);
                    text.replace("from 'three';", &format!("from '{THREE_URL}';")).into_bytes()
                } else {
                    Vec::new()
                }
            })
            .collect()
    });
    &all[index]
}

/// The content type and bytes of the asset at `path` (without the leading `/`).
pub fn get(path: &str) -> Option<(&'static str, Cow<'static, [u8]>)> {
    let i = ASSETS.iter().position(|a| a.0 == path)?;
    let a = &ASSETS[i];
    if a.0.starts_with("assets/vendor/addons/") {
        Some((a.1, Cow::Borrowed(rewritten(i))))
    } else {
        Some((a.1, Cow::Borrowed(a.2)))
    }
}

/// The paths of every asset.
pub fn paths() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().map(|a| a.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addons_import_the_vendored_module() {
        let (_, b) = get("assets/vendor/addons/loaders/GLTFLoader.js").unwrap();
        let t = String::from_utf8_lossy(&b);
        assert!(!t.contains("from 'three';"));
        assert!(t.contains("from '/assets/vendor/three.module.min.js';"));
        // Every asset the page names exists.
        let (_, html) = get("index.html").unwrap();
        let html = String::from_utf8_lossy(&html);
        for p in ["/assets/style.css", "/assets/app.js"] {
            assert!(html.contains(p) && get(&p[1..]).is_some(), "{p}");
        }
        assert!(
            !html.contains("<script>") && !html.contains("style="),
            "no inline script or style"
        );
        assert!(paths().count() > 10);
    }
}
