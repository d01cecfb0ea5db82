//! Integration tests of inbetween-shape on the meshes of `make_meshes.py`
//! (/work/shared/anchors/shape/; small ones copied to `tests/data/`, three decimated with
//! `igl.decimate` to keep the repository small).

mod data;
mod landmarks;
mod merging;
mod methods;
mod recursive;
