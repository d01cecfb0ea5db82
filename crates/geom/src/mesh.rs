//! Indexed polygon meshes.

use std::collections::HashMap;
use std::fmt;

use glam::DVec3;

use crate::Aabb;

/// Why a [`Mesh`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// A face refers to a vertex that does not exist.
    IndexOutOfRange {
        /// The face, counted from 0.
        face: usize,
        /// The offending index.
        index: u32,
        /// The number of vertices.
        vertex_count: usize,
    },
    /// A face has fewer than three corners.
    FaceTooSmall {
        /// The face, counted from 0.
        face: usize,
        /// Its number of corners.
        corners: usize,
    },
    /// The face offsets do not start at 0, decrease, or do not end at the corner count.
    MalformedOffsets,
    /// A vertex position is NaN or infinite.
    NonFinitePosition {
        /// The vertex, counted from 0.
        vertex: usize,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::IndexOutOfRange { face, index, vertex_count } => write!(
                f,
                "face {face} refers to vertex {index}, but the mesh has {vertex_count} vertices"
            ),
            MeshError::FaceTooSmall { face, corners } => {
                write!(f, "face {face} has {corners} corners; a face needs at least 3")
            }
            MeshError::MalformedOffsets => {
                write!(
                    f,
                    "face offsets must start at 0, never decrease, and end at the corner count"
                )
            }
            MeshError::NonFinitePosition { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
        }
    }
}

impl std::error::Error for MeshError {}

/// A compressed adjacency list (CSR): the neighbours of item `i` are
/// `targets[offsets[i]..offsets[i + 1]]`, sorted ascending, without duplicates.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Adjacency {
    /// `len() + 1` offsets into `targets`.
    pub offsets: Vec<u32>,
    /// The neighbour indices, row after row.
    pub targets: Vec<u32>,
}

impl Adjacency {
    /// The neighbours of item `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn neighbors(&self, i: usize) -> &[u32] {
        &self.targets[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of items (rows).
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn from_pairs(n: usize, pairs: &mut [(u32, u32)]) -> Adjacency {
        pairs.sort_unstable();
        let mut offsets = vec![0u32; n + 1];
        let mut targets = Vec::with_capacity(pairs.len());
        let mut last = None;
        for &(a, b) in pairs.iter() {
            if last == Some((a, b)) {
                continue;
            }
            last = Some((a, b));
            targets.push(b);
            offsets[a as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        Adjacency { offsets, targets }
    }
}

/// Topological facts about a mesh; see [`Mesh::topology`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    /// Vertices `V` (all of them, referenced or not).
    pub vertices: usize,
    /// Distinct undirected edges `E`.
    pub edges: usize,
    /// Faces `F`.
    pub faces: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Edges used by three or more faces.
    pub non_manifold_edges: usize,
    /// Edges used twice in the same direction (neighbouring faces with opposite orientation).
    pub inconsistent_edges: usize,
    /// Vertices referenced by no face.
    pub isolated_vertices: usize,
    /// Connected components of the referenced vertices (through faces).
    pub components: usize,
    /// Euler characteristic `χ = V − E + F`, counting referenced vertices only.
    pub euler_characteristic: i64,
}

impl Topology {
    /// Every edge has exactly two faces, consistently oriented.
    pub fn is_closed(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.faces > 0
    }

    /// No edge has three or more faces and orientation is consistent.
    ///
    /// (Vertex-manifoldness — a single fan of faces around each vertex — is not checked.)
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges == 0 && self.inconsistent_edges == 0
    }

    /// Genus `g = (2c − χ) / 2` of a closed, oriented manifold mesh with `c` components;
    /// `None` for open or non-manifold meshes, or when the formula gives no integer.
    pub fn genus(&self) -> Option<i64> {
        if !self.is_closed() || !self.is_manifold() {
            return None;
        }
        let twice = 2 * self.components as i64 - self.euler_characteristic;
        (twice >= 0 && twice % 2 == 0).then_some(twice / 2)
    }
}

/// An indexed polygon mesh: positions and faces that index them.
///
/// Faces are stored compressed: face `f` has the corners `indices[offsets[f]..offsets[f+1]]`,
/// listed counter-clockwise when seen from outside (the outward normal follows the right-hand
/// rule). Build with [`Mesh::from_triangles`] or [`Mesh::from_polygons`], which check every
/// index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// One position per vertex.
    pub positions: Vec<DVec3>,
    indices: Vec<u32>,
    offsets: Vec<u32>,
}

/// Newell's area vector of the polygon `face` (indices into `positions`).
fn area_vector(positions: &[DVec3], face: &[u32]) -> DVec3 {
    if let &[i0, i1, i2] = face {
        // The loop below for a triangle, unrolled (same operations, same order).
        let [a, b, c] = [i0, i1, i2].map(|i| positions[i as usize]);
        return (DVec3::ZERO + a.cross(b) + b.cross(c) + c.cross(a)) * 0.5;
    }
    let mut n = DVec3::ZERO;
    for i in 0..face.len() {
        let a = positions[face[i] as usize];
        let b = positions[face[(i + 1) % face.len()] as usize];
        n += a.cross(b);
    }
    n * 0.5
}

impl Mesh {
    /// A mesh of triangles.
    pub fn from_triangles(
        positions: Vec<DVec3>,
        triangles: &[[u32; 3]],
    ) -> Result<Mesh, MeshError> {
        let indices: Vec<u32> = triangles.iter().flatten().copied().collect();
        let offsets = (0..=triangles.len() as u32).map(|i| 3 * i).collect();
        Mesh::from_raw(positions, indices, offsets)
    }

    /// A mesh of polygons, each a list of at least three vertex indices.
    pub fn from_polygons<P: AsRef<[u32]>>(
        positions: Vec<DVec3>,
        polygons: &[P],
    ) -> Result<Mesh, MeshError> {
        let mut indices = Vec::new();
        let mut offsets = Vec::with_capacity(polygons.len() + 1);
        offsets.push(0);
        for p in polygons {
            indices.extend_from_slice(p.as_ref());
            offsets.push(indices.len() as u32);
        }
        Mesh::from_raw(positions, indices, offsets)
    }

    /// A mesh from its compressed face arrays (see the type's docs); `offsets` starts at 0 and
    /// has one more entry than there are faces.
    pub fn from_raw(
        positions: Vec<DVec3>,
        indices: Vec<u32>,
        offsets: Vec<u32>,
    ) -> Result<Mesh, MeshError> {
        let mesh = Mesh { positions, indices, offsets };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Checks face sizes, indices and finiteness of positions.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        for (vertex, p) in self.positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(MeshError::NonFinitePosition { vertex });
            }
        }
        let empty = self.offsets.is_empty() && self.indices.is_empty();
        let offsets_ok = self.offsets.first() == Some(&0)
            && self.offsets.windows(2).all(|w| w[0] <= w[1])
            && *self.offsets.last().unwrap_or(&0) as usize == self.indices.len();
        if !(offsets_ok || empty) {
            return Err(MeshError::MalformedOffsets);
        }
        for f in 0..self.face_count() {
            let face = self.face(f);
            if face.len() < 3 {
                return Err(MeshError::FaceTooSmall { face: f, corners: face.len() });
            }
            if let Some(&index) = face.iter().find(|&&i| i as usize >= n) {
                return Err(MeshError::IndexOutOfRange { face: f, index, vertex_count: n });
            }
        }
        Ok(())
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The corners of face `f`.
    ///
    /// # Panics
    /// If `f >= self.face_count()`.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.indices[self.offsets[f] as usize..self.offsets[f + 1] as usize]
    }

    /// Iterates over the faces, each a slice of corner indices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.offsets.windows(2).map(|w| &self.indices[w[0] as usize..w[1] as usize])
    }

    /// The flat corner array and the face offsets into it.
    pub fn raw_faces(&self) -> (&[u32], &[u32]) {
        (&self.indices, &self.offsets)
    }

    /// Whether every face is a triangle.
    pub fn is_triangle_mesh(&self) -> bool {
        self.faces().all(|f| f.len() == 3)
    }

    /// Triangles of a fan triangulation of each face (`[v0, vi, vi+1]`), in face order.
    ///
    /// Exact for triangles and convex polygons; non-convex polygons get a fan that may overlap.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::with_capacity(self.indices.len().saturating_sub(2 * self.face_count()));
        for f in self.faces() {
            for i in 1..f.len() - 1 {
                out.push([f[0], f[i], f[i + 1]]);
            }
        }
        out
    }

    /// The same mesh with every face fan-triangulated.
    pub fn triangulated(&self) -> Mesh {
        let tris = self.triangles();
        let indices = tris.iter().flatten().copied().collect();
        let offsets = (0..=tris.len() as u32).map(|i| 3 * i).collect();
        Mesh { positions: self.positions.clone(), indices, offsets }
    }

    /// Area vector of face `f` (Newell's method): its length is the polygon's area, its
    /// direction the right-hand-rule normal.
    pub fn face_area_vector(&self, f: usize) -> DVec3 {
        area_vector(&self.positions, self.face(f))
    }

    /// Unit normal of each face (zero for degenerate faces).
    pub fn face_normals(&self) -> Vec<DVec3> {
        (0..self.face_count()).map(|f| self.face_area_vector(f).normalize_or_zero()).collect()
    }

    /// [`Mesh::face_area_vector`] of every face, into `out` (cleared first). With
    /// [`Mesh::vertex_normals_from_areas`] it gives face and vertex normals from one pass over
    /// the faces, bit for bit equal to [`Mesh::face_normals`] and [`Mesh::vertex_normals`].
    pub fn face_area_vectors_into(&self, out: &mut Vec<DVec3>) {
        out.clear();
        out.reserve(self.face_count());
        out.extend(self.faces().map(|face| area_vector(&self.positions, face)));
    }

    /// Unit vertex normals (as [`Mesh::vertex_normals`]) from the face area vectors `areas`
    /// of [`Mesh::face_area_vectors_into`], into `out` (cleared first).
    ///
    /// # Panics
    /// If `areas` has fewer entries than the mesh has faces.
    pub fn vertex_normals_from_areas(&self, areas: &[DVec3], out: &mut Vec<DVec3>) {
        out.clear();
        out.resize(self.vertex_count(), DVec3::ZERO);
        for (face, &n) in self.faces().zip(&areas[..self.face_count()]) {
            for &v in face {
                out[v as usize] += n;
            }
        }
        for n in out.iter_mut() {
            *n = n.normalize_or_zero();
        }
    }

    /// Unit normal of each vertex: the area-weighted mean of its faces' normals (zero for
    /// isolated vertices).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut areas = Vec::new();
        self.face_area_vectors_into(&mut areas);
        let mut out = Vec::new();
        self.vertex_normals_from_areas(&areas, &mut out);
        out
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.face_count()).map(|f| self.face_area_vector(f).length()).sum()
    }

    /// Signed volume enclosed, by the divergence theorem over a fan triangulation:
    /// `V = Σ (a · (b × c)) / 6`. Positive for a closed mesh with outward-facing faces.
    /// Meaningful only for closed meshes.
    pub fn signed_volume(&self) -> f64 {
        let mut v = 0.0;
        for f in self.faces() {
            let a = self.positions[f[0] as usize];
            for i in 1..f.len() - 1 {
                let b = self.positions[f[i] as usize];
                let c = self.positions[f[i + 1] as usize];
                v += a.dot(b.cross(c));
            }
        }
        v / 6.0
    }

    /// Axis-aligned bounds of the positions.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(&self.positions)
    }

    /// The undirected edges `(a, b)` with `a < b`, sorted, each once.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .faces()
            .flat_map(|f| (0..f.len()).map(move |i| (f[i], f[(i + 1) % f.len()])))
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// Vertex–vertex adjacency: the vertices that share an edge with each vertex.
    pub fn vertex_adjacency(&self) -> Adjacency {
        let mut pairs = Vec::with_capacity(2 * self.indices.len());
        for f in self.faces() {
            for i in 0..f.len() {
                let (a, b) = (f[i], f[(i + 1) % f.len()]);
                if a != b {
                    pairs.push((a, b));
                    pairs.push((b, a));
                }
            }
        }
        Adjacency::from_pairs(self.vertex_count(), &mut pairs)
    }

    /// Face adjacency: the faces that share an edge with each face.
    pub fn face_adjacency(&self) -> Adjacency {
        let mut by_edge: Vec<(u32, u32, u32)> = Vec::with_capacity(self.indices.len());
        for (fi, f) in self.faces().enumerate() {
            for i in 0..f.len() {
                let (a, b) = (f[i], f[(i + 1) % f.len()]);
                by_edge.push((a.min(b), a.max(b), fi as u32));
            }
        }
        by_edge.sort_unstable();
        let mut pairs = Vec::new();
        let mut i = 0;
        while i < by_edge.len() {
            let mut j = i;
            while j < by_edge.len() && by_edge[j].0 == by_edge[i].0 && by_edge[j].1 == by_edge[i].1
            {
                j += 1;
            }
            for x in i..j {
                for y in i..j {
                    if by_edge[x].2 != by_edge[y].2 {
                        pairs.push((by_edge[x].2, by_edge[y].2));
                    }
                }
            }
            i = j;
        }
        Adjacency::from_pairs(self.face_count(), &mut pairs)
    }

    /// Vertex–face incidence: the faces around each vertex.
    pub fn vertex_faces(&self) -> Adjacency {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(self.indices.len());
        for (fi, f) in self.faces().enumerate() {
            pairs.extend(f.iter().map(|&v| (v, fi as u32)));
        }
        Adjacency::from_pairs(self.vertex_count(), &mut pairs)
    }

    /// Boundary, manifoldness, orientation consistency, components and Euler characteristic.
    pub fn topology(&self) -> Topology {
        // Directed edge counts per undirected edge.
        let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(self.indices.len());
        for f in self.faces() {
            for i in 0..f.len() {
                let (a, b) = (f[i], f[(i + 1) % f.len()]);
                let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
                if a < b { e.0 += 1 } else { e.1 += 1 }
            }
        }
        let mut boundary_edges = 0;
        let mut non_manifold_edges = 0;
        let mut inconsistent_edges = 0;
        for &(fwd, back) in edges.values() {
            match fwd + back {
                1 => boundary_edges += 1,
                2 => {}
                _ => non_manifold_edges += 1,
            }
            if fwd > 1 || back > 1 {
                inconsistent_edges += 1;
            }
        }
        // Components by union-find over face corners.
        let n = self.vertex_count();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        let mut used = vec![false; n];
        for f in self.faces() {
            for &v in f {
                used[v as usize] = true;
            }
            for w in f.windows(2) {
                let (ra, rb) = (find(&mut parent, w[0]), find(&mut parent, w[1]));
                if ra != rb {
                    parent[ra as usize] = rb;
                }
            }
        }
        let referenced = used.iter().filter(|&&u| u).count();
        let components =
            (0..n as u32).filter(|&v| used[v as usize] && find(&mut parent, v) == v).count();
        Topology {
            vertices: n,
            edges: edges.len(),
            faces: self.face_count(),
            boundary_edges,
            non_manifold_edges,
            inconsistent_edges,
            isolated_vertices: n - referenced,
            components,
            euler_characteristic: referenced as i64 - edges.len() as i64 + self.face_count() as i64,
        }
    }

    /// A unit cube `[−½, ½]³` as six outward-facing quads (8 vertices).
    pub fn unit_cube() -> Mesh {
        let p = |x: f64, y: f64, z: f64| DVec3::new(x - 0.5, y - 0.5, z - 0.5);
        let positions = vec![
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(1.0, 1.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(0.0, 0.0, 1.0),
            p(1.0, 0.0, 1.0),
            p(1.0, 1.0, 1.0),
            p(0.0, 1.0, 1.0),
        ];
        let quads: [[u32; 4]; 6] = [
            [0, 3, 2, 1], // z = 0, normal −Z
            [4, 5, 6, 7], // z = 1, +Z
            [0, 1, 5, 4], // y = 0, −Y
            [2, 3, 7, 6], // y = 1, +Y
            [0, 4, 7, 3], // x = 0, −X
            [1, 2, 6, 5], // x = 1, +X
        ];
        Mesh::from_polygons(positions, &quads).expect("valid by construction")
    }

    /// An icosphere of radius `radius`: the icosahedron subdivided `subdivisions` times, each
    /// new vertex projected to the sphere. `20·4ⁿ` triangles, `10·4ⁿ + 2` vertices.
    pub fn icosphere(radius: f64, subdivisions: u32) -> Mesh {
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut pos: Vec<DVec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
        .collect();
        let mut tris: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut midpoint = |a: u32, b: u32, pos: &mut Vec<DVec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                    pos.len() as u32 - 1
                })
            };
            let mut next = Vec::with_capacity(tris.len() * 4);
            for &[a, b, c] in &tris {
                let ab = midpoint(a, b, &mut pos);
                let bc = midpoint(b, c, &mut pos);
                let ca = midpoint(c, a, &mut pos);
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            tris = next;
        }
        let positions = pos.into_iter().map(|p| p * radius).collect();
        Mesh::from_triangles(positions, &tris).expect("valid by construction")
    }

    /// A torus around the Y axis with major radius `major`, tube radius `minor`, and
    /// `segments × sides` quads (each at least 3).
    pub fn torus(major: f64, minor: f64, segments: u32, sides: u32) -> Mesh {
        let (segments, sides) = (segments.max(3), sides.max(3));
        let mut positions = Vec::with_capacity((segments * sides) as usize);
        for i in 0..segments {
            let u = i as f64 / segments as f64 * std::f64::consts::TAU;
            for j in 0..sides {
                let v = j as f64 / sides as f64 * std::f64::consts::TAU;
                let r = major + minor * v.cos();
                positions.push(DVec3::new(r * u.cos(), minor * v.sin(), -r * u.sin()));
            }
        }
        let idx = |i: u32, j: u32| (i % segments) * sides + (j % sides);
        let quads: Vec<[u32; 4]> = (0..segments)
            .flat_map(|i| {
                (0..sides)
                    .map(move |j| [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)])
            })
            .collect();
        Mesh::from_polygons(positions, &quads).expect("valid by construction")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn cube_is_closed_genus_zero_with_unit_volume() {
        let m = Mesh::unit_cube();
        let t = m.topology();
        assert_eq!((t.vertices, t.edges, t.faces), (8, 12, 6));
        assert_eq!(t.euler_characteristic, 2);
        assert!(t.is_closed() && t.is_manifold());
        assert_eq!(t.genus(), Some(0));
        assert_close!(m.signed_volume(), 1.0, 1e-15);
        assert_close!(m.area(), 6.0, 1e-15);
        assert_close!(m.triangulated().signed_volume(), 1.0, 1e-15);
        for (f, n) in m.face_normals().iter().enumerate() {
            let c: DVec3 = m.face(f).iter().map(|&v| m.positions[v as usize]).sum::<DVec3>() / 4.0;
            assert_close!(n.dot(c), 0.5, 1e-15);
        }
    }

    #[test]
    fn icosphere_volume_approaches_the_sphere() {
        let m = Mesh::icosphere(2.0, 4);
        assert_eq!(m.vertex_count(), 10 * 256 + 2);
        assert_eq!(m.face_count(), 20 * 256);
        let t = m.topology();
        assert_eq!(t.euler_characteristic, 2);
        assert_eq!(t.genus(), Some(0));
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        // An inscribed polyhedron: slightly less, within 0.5% at 4 subdivisions.
        let v = m.signed_volume();
        assert!(v < exact && v > exact * 0.995, "{v} vs {exact}");
    }

    #[test]
    fn torus_has_genus_one() {
        let m = Mesh::torus(2.0, 0.5, 128, 64);
        let t = m.topology();
        assert_eq!(t.euler_characteristic, 0);
        assert_eq!(t.genus(), Some(1));
        // Pappus: V = 2π² R r², approached from below by the polygonal torus.
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
        let v = m.signed_volume();
        assert!(v > 0.0 && (v - exact).abs() / exact < 0.01, "{v} vs {exact}");
    }

    #[test]
    fn open_and_flipped_meshes_are_detected() {
        let m = Mesh::from_triangles(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            &[[0, 1, 2], [0, 2, 3]],
        )
        .unwrap();
        let t = m.topology();
        assert_eq!(t.boundary_edges, 4);
        assert!(!t.is_closed());
        assert_eq!(t.genus(), None);
        // Flip one face of the cube: orientation becomes inconsistent.
        let cube = Mesh::unit_cube();
        let mut faces: Vec<Vec<u32>> = cube.faces().map(|f| f.to_vec()).collect();
        faces[0].reverse();
        let flipped = Mesh::from_polygons(cube.positions.clone(), &faces).unwrap();
        assert_eq!(flipped.topology().inconsistent_edges, 4);
        assert!(!flipped.topology().is_manifold());
    }

    #[test]
    fn mesh_rejects_bad_indices() {
        let e = Mesh::from_triangles(vec![DVec3::ZERO; 3], &[[0, 1, 3]]).unwrap_err();
        assert_eq!(e, MeshError::IndexOutOfRange { face: 0, index: 3, vertex_count: 3 });
        let e = Mesh::from_polygons(vec![DVec3::ZERO; 3], &[vec![0u32, 1]]).unwrap_err();
        assert_eq!(e, MeshError::FaceTooSmall { face: 0, corners: 2 });
        let e = Mesh::from_triangles(vec![DVec3::ZERO, DVec3::NAN, DVec3::X], &[[0, 1, 2]]);
        assert_eq!(e.unwrap_err(), MeshError::NonFinitePosition { vertex: 1 });
    }

    #[test]
    fn adjacency_of_the_cube() {
        let m = Mesh::unit_cube();
        let vv = m.vertex_adjacency();
        assert_eq!(vv.len(), 8);
        for v in 0..8 {
            assert_eq!(vv.neighbors(v).len(), 3, "vertex {v}");
        }
        assert_eq!(vv.neighbors(0), &[1, 3, 4]);
        let ff = m.face_adjacency();
        for f in 0..6 {
            assert_eq!(ff.neighbors(f).len(), 4);
        }
        assert_eq!(m.vertex_faces().neighbors(0).len(), 3);
        assert_eq!(m.edges().len(), 12);
    }
}
