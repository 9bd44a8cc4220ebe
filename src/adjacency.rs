//! Per-vertex adjacency of a triangle list, in compressed rows: the one
//! place where the steps get the faces around a vertex and its neighbours.
//!
//! [`Mesh`](crate::mesh::Mesh) has half-edges for validation; the steps work
//! on plain triangle lists (the input, a coarse level, the sphere mesh) and
//! need flat arrays they can index in parallel loops. Both lists keep a
//! fixed order, on which the sums of the steps depend (so their results are
//! bit-identical run after run):
//!
//! - [`VertexFaces`]: the faces around each vertex in increasing face order;
//!   [`VertexFaces::links`] gives, per entry, the two other corners of the
//!   face in its winding order.
//! - [`Neighbours`]: each vertex's neighbours, sorted, without repeats.

/// The faces around each vertex (compressed rows, in increasing face order).
#[derive(Clone, Debug, Default)]
pub struct VertexFaces {
    offsets: Vec<u32>,
    faces: Vec<u32>,
}

impl VertexFaces {
    /// For `n` vertices and the triangles `tris` (every index below `n`).
    pub fn new(n: usize, tris: &[[u32; 3]]) -> VertexFaces {
        let mut offsets = vec![0u32; n + 1];
        for &v in tris.iter().flatten() {
            offsets[v as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut faces = vec![0u32; 3 * tris.len()];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                faces[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        VertexFaces { offsets, faces }
    }

    /// The faces around `v`.
    #[inline]
    pub fn of(&self, v: u32) -> &[u32] {
        &self.faces[self.range(v)]
    }

    /// Where the faces of `v` are in [`entries`](Self::entries) (and in
    /// any per-entry array, such as [`links`](Self::links)).
    #[inline]
    pub fn range(&self, v: u32) -> std::ops::Range<usize> {
        self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize
    }

    /// The rows: the faces of `v` are `entries()[offsets()[v]..offsets()[v + 1]]`.
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// Every (vertex, face) entry's face, vertex after vertex.
    pub fn entries(&self) -> &[u32] {
        &self.faces
    }

    pub fn vertex_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Per entry (vertex `v`, face `t`): the corners of `t` after `v` in its
    /// winding order, `[next, previous]`.
    pub fn links(&self, tris: &[[u32; 3]]) -> Vec<[u32; 2]> {
        self.corners_after::<2>(tris)
    }

    /// Per entry (vertex `v`, face `t`): the first `K` corners of `t` after
    /// `v` in its winding order (`K` = 2: [`links`](Self::links); `K` = 1:
    /// the next corner alone, in half the memory).
    pub fn corners_after<const K: usize>(&self, tris: &[[u32; 3]]) -> Vec<[u32; K]> {
        let mut out = vec![[0u32; K]; self.faces.len()];
        for v in 0..self.vertex_count() as u32 {
            for e in self.range(v) {
                let t = tris[self.faces[e] as usize];
                let i = t.iter().position(|&x| x == v).unwrap_or(0);
                for (k, o) in out[e].iter_mut().enumerate() {
                    *o = t[(i + 1 + k) % 3];
                }
            }
        }
        out
    }
}

/// Each vertex's neighbours (compressed rows, sorted, without repeats).
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    offsets: Vec<u32>,
    nbrs: Vec<u32>,
}

impl Neighbours {
    /// From the faces around each vertex of `tris`.
    pub fn new(faces: &VertexFaces, tris: &[[u32; 3]]) -> Neighbours {
        let n = faces.vertex_count();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        // Each row is gathered with repeats (two per face) before it is
        // sorted and deduplicated in place: room for the rows so far (at
        // most one neighbour per face entry) and for the longest row's
        // repeats, so that the last row does not double the buffer.
        let longest = (0..n as u32).map(|v| faces.of(v).len()).max().unwrap_or(0);
        let mut nbrs: Vec<u32> = Vec::with_capacity(faces.entries().len() + 2 * longest);
        for v in 0..n as u32 {
            let start = nbrs.len();
            for &f in faces.of(v) {
                let t = tris[f as usize];
                nbrs.extend(t.iter().copied().filter(|&u| u != v));
            }
            nbrs[start..].sort_unstable();
            let mut w = start;
            for r in start..nbrs.len() {
                if r == start || nbrs[r] != nbrs[w - 1] {
                    nbrs[w] = nbrs[r];
                    w += 1;
                }
            }
            nbrs.truncate(w);
            offsets.push(nbrs.len() as u32);
        }
        Neighbours { offsets, nbrs }
    }

    pub fn vertex_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The neighbours of `v`.
    #[inline]
    pub fn of(&self, v: u32) -> &[u32] {
        &self.nbrs[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// The rows: the neighbours of `v` are `flat()[offsets()[v]..offsets()[v + 1]]`.
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    pub fn flat(&self) -> &[u32] {
        &self.nbrs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn faces_neighbours_and_links_of_an_icosphere() {
        let (p, t) = shapes::icosphere(1);
        let vf = VertexFaces::new(p.len(), &t);
        let nb = Neighbours::new(&vf, &t);
        let links = vf.links(&t);
        for v in 0..p.len() as u32 {
            let faces = vf.of(v);
            assert!(faces.windows(2).all(|w| w[0] < w[1]), "face order");
            assert!(faces.iter().all(|&f| t[f as usize].contains(&v)));
            let expected = t.iter().filter(|f| f.contains(&v)).count();
            assert_eq!(faces.len(), expected);
            // On a closed manifold the neighbours are as many as the faces.
            let n = nb.of(v);
            assert_eq!(n.len(), faces.len());
            assert!(n.windows(2).all(|w| w[0] < w[1]), "sorted, no repeats");
            for e in vf.range(v) {
                let [a, b] = links[e];
                let f = t[vf.entries()[e] as usize];
                let i = f.iter().position(|&x| x == v).unwrap();
                assert_eq!([a, b], [f[(i + 1) % 3], f[(i + 2) % 3]]);
                assert!(n.binary_search(&a).is_ok() && n.binary_search(&b).is_ok());
            }
        }
    }

    /// The next corners are the links' first corners, and the neighbour
    /// buffer keeps the room it reserved (it doubled when the last row's
    /// repeats did not fit: 12 bytes per face of the final mesh).
    #[test]
    fn next_corners_and_the_neighbour_buffer_of_a_large_mesh() {
        let (p, t) = shapes::icosphere(4);
        let vf = VertexFaces::new(p.len(), &t);
        let next = vf.corners_after::<1>(&t);
        let links = vf.links(&t);
        assert!(next.iter().zip(&links).all(|(n, l)| n[0] == l[0]));
        let nb = Neighbours::new(&vf, &t);
        let longest = (0..p.len() as u32).map(|v| vf.of(v).len()).max().unwrap();
        assert_eq!(nb.flat().len(), vf.entries().len());
        assert!(
            nb.nbrs.capacity() <= vf.entries().len() + 2 * longest,
            "capacity {} for {} neighbours",
            nb.nbrs.capacity(),
            nb.flat().len()
        );
    }

    #[test]
    fn a_vertex_without_faces_has_empty_rows() {
        let t = [[0u32, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
        let vf = VertexFaces::new(5, &t);
        let nb = Neighbours::new(&vf, &t);
        assert!(vf.of(4).is_empty() && nb.of(4).is_empty());
        assert_eq!(nb.of(0), &[1, 2, 3]);
    }
}
