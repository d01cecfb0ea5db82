use geom::{DVec3, Mesh};

use crate::BlendError;

/// The offsets of one shape from the base, on the vertices that move.
///
/// `indices` are strictly increasing vertex indices; `deltas[k]` is the offset of vertex
/// `indices[k]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseDelta {
    indices: Vec<u32>,
    deltas: Vec<DVec3>,
}

impl SparseDelta {
    /// From explicit pairs: `indices` strictly increasing, each `< vertex_count`, one finite
    /// delta per index.
    pub fn new(
        vertex_count: usize,
        indices: Vec<u32>,
        deltas: Vec<DVec3>,
    ) -> Result<SparseDelta, BlendError> {
        if indices.len() != deltas.len() {
            return Err(BlendError::LengthMismatch {
                what: "sparse delta indices and deltas",
                expected: indices.len(),
                got: deltas.len(),
            });
        }
        for (k, &i) in indices.iter().enumerate() {
            if i as usize >= vertex_count {
                return Err(BlendError::VertexOutOfRange { index: i as usize, vertex_count });
            }
            if k > 0 && indices[k - 1] >= i {
                return Err(BlendError::IndicesNotIncreasing { position: k });
            }
            if !deltas[k].is_finite() {
                return Err(BlendError::NonFinite { vertex: i as usize });
            }
        }
        Ok(SparseDelta { indices, deltas })
    }

    /// The offsets `shape − base` of the vertices whose offset is longer than `threshold`
    /// (0 keeps every vertex that moves at all).
    pub fn from_shapes(
        base: &[DVec3],
        shape: &[DVec3],
        threshold: f64,
    ) -> Result<SparseDelta, BlendError> {
        if base.len() != shape.len() {
            return Err(BlendError::LengthMismatch {
                what: "shape vertices",
                expected: base.len(),
                got: shape.len(),
            });
        }
        let mut indices = Vec::new();
        let mut deltas = Vec::new();
        for (i, (b, s)) in base.iter().zip(shape).enumerate() {
            if !s.is_finite() {
                return Err(BlendError::NonFinite { vertex: i });
            }
            let d = *s - *b;
            if d != DVec3::ZERO && d.length() > threshold {
                indices.push(i as u32);
                deltas.push(d);
            }
        }
        Ok(SparseDelta { indices, deltas })
    }

    /// The offsets of `target` from `base`, after checking that both meshes have the same
    /// vertex count and the same faces (same corners in the same order).
    pub fn from_meshes(base: &Mesh, target: &Mesh) -> Result<SparseDelta, BlendError> {
        check_same_connectivity(base, target)?;
        SparseDelta::from_shapes(&base.positions, &target.positions, 0.0)
    }

    /// The moved vertices, strictly increasing.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// The offsets, one per index.
    pub fn deltas(&self) -> &[DVec3] {
        &self.deltas
    }

    /// Number of moved vertices.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether no vertex moves.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The entries whose vertex lies in `lo..hi`, as a range into `indices`/`deltas`.
    pub(crate) fn range(&self, lo: u32, hi: u32) -> std::ops::Range<usize> {
        let a = self.indices.partition_point(|&i| i < lo);
        let b = self.indices.partition_point(|&i| i < hi);
        a..b
    }
}

/// Errors unless `target` has `base`'s vertex count and faces.
pub(crate) fn check_same_connectivity(base: &Mesh, target: &Mesh) -> Result<(), BlendError> {
    if base.vertex_count() != target.vertex_count() {
        return Err(BlendError::LengthMismatch {
            what: "vertices",
            expected: base.vertex_count(),
            got: target.vertex_count(),
        });
    }
    if base.face_count() != target.face_count() {
        return Err(BlendError::LengthMismatch {
            what: "faces",
            expected: base.face_count(),
            got: target.face_count(),
        });
    }
    for (f, (a, b)) in base.faces().zip(target.faces()).enumerate() {
        if a != b {
            return Err(BlendError::FaceDiffers {
                face: f,
                base: a.iter().map(|&i| i as usize + 1).collect(),
                target: b.iter().map(|&i| i as usize + 1).collect(),
            });
        }
    }
    Ok(())
}
