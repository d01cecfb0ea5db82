//! The interactive editor of inbetween, `inbetween serve`: a local web application served by
//! the binary (Parent §4.1: an interactive interface to set key values and shape the
//! interpolation by manipulating tangents; §4.2: an interpreted language whose animation
//! changes as instructions are typed).
//!
//! - [`server`]: the `tiny_http` server (127.0.0.1 by default, a random access token).
//! - [`app`]: routing, security checks and the JSON API, independent of the HTTP library.
//! - [`security`]: token, Host/Origin checks against DNS rebinding, path confinement, body
//!   limits.
//! - [`store`]: version tags, atomic saves that refuse to overwrite a file changed on disk,
//!   autosave side files.
//! - [`edit`]: lossless edits of `.inb` key statements (only the edited bytes change).
//! - [`curvedoc`]: edits of curve JSON files (keys, handles, types, easing, extrapolation).
//! - [`assets`]: the embedded web assets (ES modules, three.js vendored).
//!
//! The design and the mapping of edits to text are described in `docs/editor.md`.

pub mod app;
pub mod assets;
pub mod curvedoc;
pub mod edit;
pub mod security;
pub mod server;
pub mod store;

pub use app::{App, Request, Response};
pub use server::{Config, Running, StartError, start};
