//! Integration tests of inbetween-morph against the reference scripts' outputs
//! (`tests/data/ref_*.png`, made by `tests/data/make_goldens.sh` with
//! `shared/anchors/morph/beier_neely_ref.py` and `mesh_warp_ref.py`).

extern crate inbetween_morph as morph;

mod common;
mod feature;
mod mesh;
mod properties;
mod sequence;
