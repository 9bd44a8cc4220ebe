//! The progressive mesh: connectivity that can be coarsened by half-edge
//! collapses and refined again by replaying them in reverse as vertex
//! splits (Hoppe 1996; Praun & Hoppe 2003). Step 2 and the visibility
//! fallback of step 4 collapse; step 5 splits. Positions live outside: this
//! type only knows which vertex is where in which face.
//!
//! A collapse `removed -> kept` deletes the two faces on the edge and
//! rewrites `removed` to `kept` in every other face around `removed`. Dead
//! faces keep their last corners, so undoing a collapse only needs the list
//! of rewritten faces.

use smallvec::SmallVec;

use crate::mesh::NONE;

/// The faces around one vertex of a [`ProgressiveMesh`].
type FaceList = SmallVec<[u32; 6]>;

/// One half-edge collapse, replayable as a vertex split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Collapse {
    /// The vertex that disappears (and reappears at the split).
    pub removed: u32,
    /// The vertex that stays; at the split it is the vertex that is split.
    pub kept: u32,
    /// The third corners of the two faces on the edge: `left` is the corner
    /// of the face in which the edge runs kept -> removed, `right` the one in
    /// which it runs removed -> kept.
    pub left: u32,
    pub right: u32,
    /// The two faces that vanish (`[face with left, face with right]`).
    pub dead: [u32; 2],
    relinked_start: u32,
    relinked_end: u32,
}

#[derive(Clone, Debug)]
pub struct ProgressiveMesh {
    tris: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vertex_alive: Vec<bool>,
    /// The faces around each vertex, six inline (most vertices have no
    /// more): 32 bytes per vertex, no heap block of their own.
    vf: Vec<FaceList>,
    collapses: Vec<Collapse>,
    relinked: Vec<u32>,
    alive_vertices: usize,
    alive_faces: usize,
}

/// A compact copy of the current level: local vertex ids `0..vertices.len()`.
#[derive(Clone, Debug, Default)]
pub struct SubMesh {
    /// Original id of each local vertex.
    pub vertices: Vec<u32>,
    /// Local id of each original vertex, `NONE` if it is not at this level.
    pub local: Vec<u32>,
    /// Faces in local ids, outward wound.
    pub tris: Vec<[u32; 3]>,
    /// Original face id of each local face.
    pub faces: Vec<u32>,
}

impl ProgressiveMesh {
    /// Starts from a full, valid, outward-wound mesh with `n` vertices.
    /// Vertices used by no face are marked dead from the start.
    pub fn new(n: usize, tris: &[[u32; 3]]) -> Self {
        let mut vf = vec![FaceList::new(); n];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        let vertex_alive: Vec<bool> = vf.iter().map(|l| !l.is_empty()).collect();
        let alive_vertices = vertex_alive.iter().filter(|&&a| a).count();
        ProgressiveMesh {
            tris: tris.to_vec(),
            face_alive: vec![true; tris.len()],
            vertex_alive,
            vf,
            collapses: Vec::new(),
            relinked: Vec::new(),
            alive_vertices,
            alive_faces: tris.len(),
        }
    }

    pub fn vertex_count(&self) -> usize {
        self.vf.len()
    }
    pub fn face_count(&self) -> usize {
        self.tris.len()
    }
    pub fn alive_vertices(&self) -> usize {
        self.alive_vertices
    }
    pub fn alive_faces(&self) -> usize {
        self.alive_faces
    }
    pub fn is_vertex_alive(&self, v: u32) -> bool {
        self.vertex_alive[v as usize]
    }
    pub fn is_face_alive(&self, f: u32) -> bool {
        self.face_alive[f as usize]
    }
    /// Current corners of face `f` (its last corners if it is dead).
    pub fn tri(&self, f: u32) -> [u32; 3] {
        self.tris[f as usize]
    }
    /// Alive faces around `v`, in no particular order.
    pub fn faces_of(&self, v: u32) -> &[u32] {
        &self.vf[v as usize]
    }
    /// Every collapse so far, in the order performed.
    pub fn collapses(&self) -> &[Collapse] {
        &self.collapses
    }
    /// Faces whose `removed` corner the collapse rewrote to `kept`.
    /// Gives back the spare room of the collapse history (its vectors grow
    /// by doubling while the collapses are made; up to half of each is
    /// unused when simplification ends, and step 5 only shortens them).
    pub fn shrink_history(&mut self) {
        self.collapses.shrink_to_fit();
        self.relinked.shrink_to_fit();
    }

    pub fn relinked(&self, c: &Collapse) -> &[u32] {
        &self.relinked[c.relinked_start as usize..c.relinked_end as usize]
    }

    /// Neighbours of `v` in counter-clockwise order (for the outward winding).
    pub fn ring(&self, v: u32) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.vf[v as usize].len());
        self.ring_into(v, &mut out);
        out
    }

    /// As [`ring`](Self::ring), into a reused buffer.
    pub fn ring_into(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        let faces = &self.vf[v as usize];
        if faces.is_empty() {
            return;
        }
        // Each face (v, a, b) links a -> b; follow the links.
        let mut pairs: Vec<(u32, u32)> = faces
            .iter()
            .map(|&f| Self::opposite_edge(self.tris[f as usize], v))
            .collect();
        let first = pairs[0].0;
        let mut cur = first;
        loop {
            out.push(cur);
            let Some(i) = pairs.iter().position(|p| p.0 == cur) else {
                break;
            };
            let next = pairs[i].1;
            pairs.swap_remove(i);
            if next == first || pairs.is_empty() {
                break;
            }
            cur = next;
        }
    }

    /// For a face containing `v`, the other two corners (a, b) such that the
    /// face is (v, a, b) up to rotation.
    pub fn opposite_edge(t: [u32; 3], v: u32) -> (u32, u32) {
        if t[0] == v {
            (t[1], t[2])
        } else if t[1] == v {
            (t[2], t[0])
        } else {
            (t[0], t[1])
        }
    }

    /// The two faces on edge (a, b): `[face where a -> b, face where b -> a]`,
    /// or `None` when the edge does not exist.
    pub fn edge_faces(&self, a: u32, b: u32) -> Option<[u32; 2]> {
        let (mut ab, mut ba) = (NONE, NONE);
        for &f in &self.vf[a as usize] {
            let (x, y) = Self::opposite_edge(self.tris[f as usize], a);
            if x == b {
                ab = f;
            } else if y == b {
                ba = f;
            }
        }
        (ab != NONE && ba != NONE).then_some([ab, ba])
    }

    /// The first legal collapse `(removed, kept)`: the alive vertices in
    /// index order, each one's ring in order ([`can_collapse`](Self::can_collapse)).
    /// `None` when no edge can be collapsed (a tetrahedron, or every edge
    /// refused by the link condition).
    pub fn any_collapse(&self) -> Option<(u32, u32)> {
        (0..self.vertex_count() as u32)
            .filter(|&v| self.is_vertex_alive(v))
            .find_map(|v| {
                self.ring(v)
                    .into_iter()
                    .find(|&u| self.can_collapse(v, u))
                    .map(|u| (v, u))
            })
    }

    /// Whether collapsing `removed -> kept` keeps the mesh a simplicial
    /// sphere: the edge exists, the common neighbours of its ends are exactly
    /// the two opposite corners (the link condition of Dey et al.), and the
    /// mesh has more than 4 vertices (never below a tetrahedron).
    pub fn can_collapse(&self, removed: u32, kept: u32) -> bool {
        if self.alive_vertices <= 4
            || !self.vertex_alive[removed as usize]
            || !self.vertex_alive[kept as usize]
        {
            return false;
        }
        let Some([f_ab, f_ba]) = self.edge_faces(kept, removed) else {
            return false;
        };
        let left = Self::third(self.tris[f_ab as usize], kept, removed);
        let right = Self::third(self.tris[f_ba as usize], kept, removed);
        if left == right {
            return false;
        }
        // No neighbour of `removed` but `left` and `right` is one of `kept`.
        let (vr, vk) = (&self.vf[removed as usize], &self.vf[kept as usize]);
        let other = |w: u32| w != removed && w != kept && w != left && w != right;
        if vr.len() * vk.len() <= 256 {
            !vr.iter().any(|&f| {
                self.tris[f as usize]
                    .iter()
                    .any(|&w| other(w) && vk.iter().any(|&g| self.tris[g as usize].contains(&w)))
            })
        } else {
            // High valences (the coarse levels of long thin parts): kept's
            // neighbours sorted once instead of a scan per neighbour.
            let mut nk: Vec<u32> = vk
                .iter()
                .flat_map(|&g| self.tris[g as usize])
                .filter(|&w| other(w))
                .collect();
            nk.sort_unstable();
            !vr.iter().any(|&f| {
                self.tris[f as usize]
                    .iter()
                    .any(|&w| other(w) && nk.binary_search(&w).is_ok())
            })
        }
    }

    fn third(t: [u32; 3], a: u32, b: u32) -> u32 {
        *t.iter()
            .find(|&&w| w != a && w != b)
            .expect("a face has three distinct corners")
    }

    /// Collapses `removed` into `kept`. The caller checks [`can_collapse`](Self::can_collapse)
    /// first; this panics on an edge that does not exist.
    pub fn collapse(&mut self, removed: u32, kept: u32) -> Collapse {
        let [f_left, f_right] = self
            .edge_faces(kept, removed)
            .expect("collapse of an edge that does not exist");
        let left = Self::third(self.tris[f_left as usize], kept, removed);
        let right = Self::third(self.tris[f_right as usize], kept, removed);
        let start = self.relinked.len() as u32;
        let faces = std::mem::take(&mut self.vf[removed as usize]);
        for &f in &faces {
            if f == f_left || f == f_right {
                continue;
            }
            let t = &mut self.tris[f as usize];
            for w in t.iter_mut() {
                if *w == removed {
                    *w = kept;
                }
            }
            self.vf[kept as usize].push(f);
            self.relinked.push(f);
        }
        for d in [f_left, f_right] {
            self.face_alive[d as usize] = false;
            for w in self.tris[d as usize] {
                if w != removed {
                    let l = &mut self.vf[w as usize];
                    if let Some(i) = l.iter().position(|&g| g == d) {
                        l.swap_remove(i);
                    }
                }
            }
        }
        self.vertex_alive[removed as usize] = false;
        self.alive_vertices -= 1;
        self.alive_faces -= 2;
        let c = Collapse {
            removed,
            kept,
            left,
            right,
            dead: [f_left, f_right],
            relinked_start: start,
            relinked_end: self.relinked.len() as u32,
        };
        self.collapses.push(c);
        c
    }

    /// Undoes the last collapse (a vertex split) and returns it.
    pub fn split(&mut self) -> Option<Collapse> {
        let c = self.collapses.pop()?;
        let (removed, kept) = (c.removed, c.kept);
        for i in c.relinked_start..c.relinked_end {
            let f = self.relinked[i as usize];
            for w in self.tris[f as usize].iter_mut() {
                if *w == kept {
                    *w = removed;
                }
            }
            let l = &mut self.vf[kept as usize];
            if let Some(j) = l.iter().position(|&g| g == f) {
                l.swap_remove(j);
            }
            self.vf[removed as usize].push(f);
        }
        self.relinked.truncate(c.relinked_start as usize);
        for d in c.dead {
            self.face_alive[d as usize] = true;
            for w in self.tris[d as usize] {
                self.vf[w as usize].push(d);
            }
        }
        self.vertex_alive[removed as usize] = true;
        self.alive_vertices += 1;
        self.alive_faces += 2;
        Some(c)
    }

    /// Undoes the split `c` that [`split`](Self::split) just returned,
    /// when no other split or collapse came between them but splits of
    /// other vertices whose faces share no vertex with the faces of `c`'s
    /// two ends: the mesh, its history and every face list come back as
    /// they were before the split, bit for bit (unlike [`collapse`](Self::collapse),
    /// which reorders the face lists). `kept_faces` is
    /// [`faces_of`](Self::faces_of)`(c.kept)` as it was before the split.
    pub fn unsplit(&mut self, c: &Collapse, kept_faces: &[u32]) {
        let (removed, kept) = (c.removed, c.kept);
        debug_assert_eq!(self.relinked.len(), c.relinked_start as usize);
        // The split pushed the relinked faces onto removed's (empty) list
        // in the history's order, then the two dead faces.
        let faces = std::mem::take(&mut self.vf[removed as usize]);
        for &f in &faces {
            if c.dead.contains(&f) {
                continue;
            }
            for w in self.tris[f as usize].iter_mut() {
                if *w == removed {
                    *w = kept;
                }
            }
            self.relinked.push(f);
        }
        debug_assert_eq!(self.relinked.len(), c.relinked_end as usize);
        self.vf[kept as usize] = FaceList::from_slice(kept_faces);
        for d in c.dead {
            self.face_alive[d as usize] = false;
            for w in self.tris[d as usize] {
                if w != removed && w != kept {
                    let l = &mut self.vf[w as usize];
                    if let Some(i) = l.iter().rposition(|&g| g == d) {
                        l.remove(i);
                    }
                }
            }
        }
        self.vertex_alive[removed as usize] = false;
        self.alive_vertices -= 1;
        self.alive_faces -= 2;
        self.collapses.push(*c);
    }

    /// A compact copy of the current level.
    pub fn extract(&self) -> SubMesh {
        let mut local = vec![NONE; self.vf.len()];
        let mut vertices = Vec::with_capacity(self.alive_vertices);
        for (v, &a) in self.vertex_alive.iter().enumerate() {
            if a {
                local[v] = vertices.len() as u32;
                vertices.push(v as u32);
            }
        }
        let mut tris = Vec::with_capacity(self.alive_faces);
        let mut faces = Vec::with_capacity(self.alive_faces);
        for (f, t) in self.tris.iter().enumerate() {
            if self.face_alive[f] {
                tris.push(t.map(|v| local[v as usize]));
                faces.push(f as u32);
            }
        }
        SubMesh {
            vertices,
            local,
            tris,
            faces,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn collapse_to_tetrahedron_and_back() {
        let (_, tris) = shapes::icosphere(2);
        let n = 162;
        let mut pm = ProgressiveMesh::new(n, &tris);
        let original = pm.tris.clone();
        // Greedy: collapse any valid edge until a tetrahedron remains.
        while pm.alive_vertices() > 4 {
            let Some((v, u)) = pm.any_collapse() else {
                panic!(
                    "no collapsible edge left at {} vertices",
                    pm.alive_vertices()
                );
            };
            pm.collapse(v, u);
        }
        assert_eq!(pm.alive_faces(), 4);
        let sub = pm.extract();
        assert_eq!(sub.vertices.len(), 4);
        while pm.split().is_some() {}
        assert_eq!(pm.tris, original);
        assert_eq!(pm.alive_vertices(), n);
        for v in 0..n as u32 {
            assert_eq!(pm.ring(v).len(), pm.faces_of(v).len());
        }
    }

    #[test]
    fn unsplit_restores_the_mesh_bit_for_bit() {
        let (_, tris) = shapes::icosphere(3);
        let n = 642;
        let mut pm = ProgressiveMesh::new(n, &tris);
        while pm.alive_vertices() > 40 {
            let (v, u) = pm.any_collapse().expect("a collapsible edge");
            pm.collapse(v, u);
        }
        // Splits one at a time: each undone and redone.
        while let Some(&next) = pm.collapses().last() {
            let before = pm.clone();
            let saved: Vec<u32> = pm.faces_of(next.kept).to_vec();
            let c = pm.split().unwrap();
            assert_eq!(c, next);
            pm.unsplit(&c, &saved);
            assert_eq!(pm.tris, before.tris);
            assert_eq!(pm.vf, before.vf);
            assert_eq!(pm.relinked, before.relinked);
            assert_eq!(pm.collapses, before.collapses);
            assert_eq!(pm.face_alive, before.face_alive);
            assert_eq!(pm.vertex_alive, before.vertex_alive);
            assert_eq!(
                (pm.alive_vertices, pm.alive_faces),
                (before.alive_vertices, before.alive_faces)
            );
            pm.split();
        }
        assert_eq!(pm.tris, tris);
    }
}

#[cfg(test)]
mod face_list_size {
    /// The inline list is as large as a vector header and a pointer.
    #[test]
    fn a_face_list_is_32_bytes() {
        assert_eq!(std::mem::size_of::<super::FaceList>(), 32);
    }
}
