//! Integration tests of inbetween-deform: goldens made by the anchor harnesses
//! (`tests/data/gen_goldens.py`: Blender 4.2 lattice, `SimpleDeform` and proportional editing;
//! `PyGeM`'s FFD as reproduced by the anchors' `ref_formulas.py`) and end-to-end properties.

mod connected;
mod goldens;
mod properties;

use std::path::PathBuf;

use geom::{DVec3, Mesh};

/// Reads a test mesh (OBJ: `v` and `f` lines only, as `make_mesh.py` writes them).
pub(crate) fn read_obj(name: &str) -> Mesh {
    let path = data_dir().join("meshes").join(format!("{name}.obj"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut pos = Vec::new();
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|t| t.parse().expect("number")).collect();
                pos.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => faces.push(
                it.map(|t| t.split('/').next().expect("index").parse::<u32>().expect("index") - 1)
                    .collect(),
            ),
            _ => {}
        }
    }
    Mesh::from_polygons(pos, &faces).expect("valid mesh")
}

pub(crate) fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("data")
}
