//! The editor's web assets, embedded in the binary: plain ES modules (no bundler), a style
//! sheet and the vendored three.js (MIT, see `assets/vendor/README.txt`).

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

/// The content type and bytes of the asset at `path` (without the leading `/`).
pub fn get(path: &str) -> Option<(&'static str, &'static [u8])> {
    ASSETS.iter().find(|a| a.0 == path).map(|a| (a.1, a.2))
}

/// The paths of every asset.
pub fn paths() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().map(|a| a.0)
}
