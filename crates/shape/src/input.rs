//! Input contract for the correspondence methods: closed, manifold, genus-0 triangle meshes.

use std::fmt;

use geom::Mesh;

/// Why a mesh is not a valid closed genus-0 surface.
#[derive(Clone, Debug, PartialEq)]
pub enum InputError {
    /// A face is not a triangle.
    NotTriangles {
        /// The first non-triangle face.
        face: usize,
    },
    /// Some edge has one face or three or more.
    NotClosed {
        /// Edges with one face.
        boundary_edges: usize,
        /// Edges with three or more faces.
        non_manifold_edges: usize,
    },
    /// Neighbouring faces have opposite orientation.
    Inconsistent {
        /// Edges used twice in the same direction.
        edges: usize,
    },
    /// A vertex's faces do not form a single fan.
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
    },
    /// A vertex is used by no face.
    IsolatedVertex {
        /// The vertex.
        vertex: usize,
    },
    /// More than one connected piece.
    Components {
        /// How many.
        count: usize,
    },
    /// The surface has handles (genus ≥ 1) and cannot be mapped to a sphere.
    Genus {
        /// The genus.
        genus: i64,
    },
    /// A triangle repeats a vertex.
    DegenerateFace {
        /// The face.
        face: usize,
    },
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::NotTriangles { face } => {
                write!(f, "face {face} is not a triangle; triangulate the mesh first")
            }
            InputError::NotClosed { boundary_edges, non_manifold_edges } => write!(
                f,
                "the mesh is not a closed manifold surface: {boundary_edges} boundary edges, {non_manifold_edges} edges with 3 or more faces"
            ),
            InputError::Inconsistent { edges } => write!(
                f,
                "the mesh is not consistently oriented: {edges} edges are used twice in the same direction"
            ),
            InputError::NonManifoldVertex { vertex } => {
                write!(f, "vertex {vertex} is non-manifold: its faces form more than one fan")
            }
            InputError::IsolatedVertex { vertex } => {
                write!(f, "vertex {vertex} is used by no face; remove unreferenced vertices")
            }
            InputError::Components { count } => {
                write!(f, "the mesh has {count} connected components; one is needed")
            }
            InputError::Genus { genus } => write!(
                f,
                "the mesh has genus {genus} (it has {genus} handle(s)/hole(s) through it); only genus-0 (sphere-like) surfaces can be mapped to the sphere"
            ),
            InputError::DegenerateFace { face } => {
                write!(f, "triangle {face} repeats a vertex")
            }
        }
    }
}

impl std::error::Error for InputError {}

/// Checks that `mesh` is a closed, consistently oriented, vertex-manifold, connected genus-0
/// triangle mesh without unreferenced vertices (uses [`Mesh::topology`]).
pub fn check_closed_genus0(mesh: &Mesh) -> Result<(), InputError> {
    if let Some(face) = mesh.faces().position(|f| f.len() != 3) {
        return Err(InputError::NotTriangles { face });
    }
    for (i, f) in mesh.faces().enumerate() {
        if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
            return Err(InputError::DegenerateFace { face: i });
        }
    }
    let t = mesh.topology();
    if !t.is_closed() {
        return Err(InputError::NotClosed {
            boundary_edges: t.boundary_edges,
            non_manifold_edges: t.non_manifold_edges,
        });
    }
    if t.inconsistent_edges > 0 {
        return Err(InputError::Inconsistent { edges: t.inconsistent_edges });
    }
    if t.isolated_vertices > 0 {
        let used = {
            let mut u = vec![false; mesh.vertex_count()];
            mesh.faces().flatten().for_each(|&v| u[v as usize] = true);
            u
        };
        let vertex = used.iter().position(|u| !u).unwrap_or(0);
        return Err(InputError::IsolatedVertex { vertex });
    }
    if t.components != 1 {
        return Err(InputError::Components { count: t.components });
    }
    // Vertex manifoldness: each vertex's wedges (directed edge next→prev) form one cycle.
    let vf = mesh.vertex_faces();
    for v in 0..mesh.vertex_count() {
        let fs = vf.neighbors(v);
        let mut next = Vec::with_capacity(fs.len());
        for &fi in fs {
            let f = mesh.face(fi as usize);
            let k = f.iter().position(|&x| x as usize == v).unwrap_or(0);
            next.push((f[(k + 1) % 3], f[(k + 2) % 3]));
        }
        // Walk the fan from the first wedge.
        let mut count = 1;
        let mut cur = next[0].1;
        let start = next[0].0;
        while cur != start && count <= next.len() {
            match next.iter().find(|w| w.0 == cur) {
                Some(w) => {
                    cur = w.1;
                    count += 1;
                }
                None => break,
            }
        }
        if count != next.len() {
            return Err(InputError::NonManifoldVertex { vertex: v });
        }
    }
    match t.genus() {
        Some(0) => Ok(()),
        Some(genus) => Err(InputError::Genus { genus }),
        None => Err(InputError::NotClosed {
            boundary_edges: t.boundary_edges,
            non_manifold_edges: t.non_manifold_edges,
        }),
    }
}
