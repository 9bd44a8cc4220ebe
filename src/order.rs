//! Large meshes are mapped in a spatial order: steps 2 to 5 and the final
//! phase run on a copy of the mesh whose vertices are sorted along a Morton
//! (Z-order) curve of their normalized positions and whose faces are sorted
//! by their first vertex in that order; the map is put back in the input's
//! order before the certificate and the metrics.
//!
//! Every stage visits a vertex together with its ring (a collapse, a split,
//! a vertex step, a face's corners), so the cache misses of a large mesh
//! depend on how far apart in memory neighbours are, and a mesh whose
//! numbering has nothing to do with its geometry (written by a tool that
//! renumbers, or shuffled) maps far slower. Measured with
//! `scripts/bench_compare.sh -r 20a7ad2 -n 2 -- n800.obj n800_shuf.obj
//! --repeat 1` (AMD EPYC, 2 threads; the files are nefertiti refined twice,
//! 799,506 vertices, written by `bench_pipeline --subdivide 2 --save
//! n800.obj`, and the same with `--shuffle 1`, its vertices and faces
//! renumbered at random), at 2747e79 (so with the memory and level changes
//! after this one): as the refinement numbers it, 19.12 s against 19.89 s
//! (medians; ratio 0.962); shuffled, 21.2 s against 33.1 s (0.640; its
//! final phase 4.8-6.5 s against 11.2-14.5 s). The sorted copy of the
//! faces and the two numberings cost about 30 MB at that size (the
//! positions' copy replaces the normalized positions). Below
//! [`SPATIAL_ORDER_FROM`] vertices the order matters much less
//! (nefertiti itself, 49,971 vertices: `bench_pipeline --shuffle 1` took
//! 1.576 s against 1.409 s as read, one run of 3 repeats each) and the
//! mesh is mapped as it comes, so
//! that the maps of smaller meshes are those of the releases before this
//! one.
//!
//! The order depends on the positions and on the input's numbering only
//! through ties (equal codes, faces with the same first vertex, broken by
//! the input's index), and not on the thread count. Like any change of
//! numbering it gives another map (the rounding of every sum differs):
//! as valid, with figures that move as those of a mesh turned by a
//! millionth of a radian do (`energy_study --rotate`).
//!
//! Errors of the stages that name a vertex or a face ("vertex 12",
//! "face 7") are renamed to the input's indices ([`SpatialOrder::rename`]).

use glam::DVec3;
use rayon::prelude::*;

use crate::error::Error;
use crate::optimize::Threads;

/// Meshes of at least this many vertices are mapped in the spatial order.
pub const SPATIAL_ORDER_FROM: usize = 1 << 17;

/// The numbering of the sorted copy: `vertices[new] = old`, `faces[new] = old`.
pub struct SpatialOrder {
    vertices: Vec<u32>,
    /// `rank[old] = new`.
    rank: Vec<u32>,
    faces: Vec<u32>,
}

/// Bits per axis of the Morton code (3 x 21 = 63).
const BITS: u32 = 21;

/// `x` (below 2^21) with two zero bits after each of its bits.
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// The Morton code of `p` in the box `lo + [0, side]^3`.
fn morton(p: DVec3, lo: DVec3, side: f64) -> u64 {
    let top = ((1u64 << BITS) - 1) as f64;
    let q = |c: f64, l: f64| ((c - l) / side * top).clamp(0.0, top) as u64;
    spread(q(p.x, lo.x)) | (spread(q(p.y, lo.y)) << 1) | (spread(q(p.z, lo.z)) << 2)
}

impl SpatialOrder {
    /// The order of the mesh `(positions, tris)` when it has at least
    /// [`SPATIAL_ORDER_FROM`] vertices, else `None` (mapped as it is).
    pub fn of(positions: &[DVec3], tris: &[[u32; 3]], threads: &Threads) -> Option<Self> {
        (positions.len() >= SPATIAL_ORDER_FROM).then(|| threads.run(|| Self::new(positions, tris)))
    }

    /// The order of any mesh (the sorts run on the current rayon pool).
    pub fn new(positions: &[DVec3], tris: &[[u32; 3]]) -> Self {
        // The box of the vertices the faces use (a vertex used by none may
        // be anywhere; its code is clamped to the box).
        let (lo, hi) = tris.iter().flatten().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &v| (lo.min(positions[v as usize]), hi.max(positions[v as usize])),
        );
        let side = (hi - lo).max_element();
        let (lo, side) = if side > 0.0 && side.is_finite() {
            (lo, side)
        } else {
            (DVec3::ZERO, 1.0)
        };
        let mut keyed: Vec<(u64, u32)> = positions
            .par_iter()
            .enumerate()
            .map(|(v, &p)| (morton(p, lo, side), v as u32))
            .collect();
        keyed.par_sort_unstable();
        let vertices: Vec<u32> = keyed.into_iter().map(|(_, v)| v).collect();
        let mut rank = vec![0u32; vertices.len()];
        for (new, &old) in vertices.iter().enumerate() {
            rank[old as usize] = new as u32;
        }
        let mut keyed: Vec<(u32, u32)> = tris
            .par_iter()
            .enumerate()
            .map(|(f, t)| (t.iter().map(|&v| rank[v as usize]).min().unwrap(), f as u32))
            .collect();
        keyed.par_sort_unstable();
        let faces = keyed.into_iter().map(|(_, f)| f).collect();
        SpatialOrder {
            vertices,
            rank,
            faces,
        }
    }

    /// The positions in the sorted order.
    pub fn positions(&self, p: &[DVec3]) -> Vec<DVec3> {
        self.vertices.iter().map(|&v| p[v as usize]).collect()
    }

    /// The faces in the sorted order, over the sorted vertices (each
    /// face's corners in their order). Not after [`SpatialOrder::forget_rank`].
    pub fn triangles(&self, t: &[[u32; 3]]) -> Vec<[u32; 3]> {
        self.faces
            .iter()
            .map(|&f| t[f as usize].map(|v| self.rank[v as usize]))
            .collect()
    }

    /// Frees what only [`SpatialOrder::triangles`] needs (4 bytes per vertex).
    pub fn forget_rank(&mut self) {
        self.rank = Vec::new();
    }

    /// Values per vertex of the sorted copy, put back in the input's order.
    pub fn restore(&self, sorted: &[DVec3]) -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; sorted.len()];
        for (&old, &p) in self.vertices.iter().zip(sorted) {
            out[old as usize] = p;
        }
        out
    }

    /// `e` with every "vertex N" and "face N" of its message naming the
    /// input's vertex or face instead of the sorted copy's.
    pub fn rename(&self, mut e: Error) -> Error {
        let mut out = String::with_capacity(e.message.len());
        let mut rest = e.message.as_str();
        while !rest.is_empty() {
            let hit = ["vertex ", "face "]
                .iter()
                .filter_map(|w| rest.find(w).map(|i| (i, *w)))
                .min();
            let Some((i, word)) = hit else {
                out.push_str(rest);
                break;
            };
            let after = i + word.len();
            out.push_str(&rest[..after]);
            rest = &rest[after..];
            let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
            let table = if word == "vertex " {
                &self.vertices
            } else {
                &self.faces
            };
            match rest[..digits]
                .parse::<usize>()
                .ok()
                .and_then(|n| table.get(n))
            {
                Some(old) => out.push_str(&old.to_string()),
                None => out.push_str(&rest[..digits]),
            }
            rest = &rest[digits..];
        }
        e.message = out;
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Status;

    #[test]
    fn spread_puts_two_zero_bits_after_each_bit() {
        for x in [0u64, 1, 2, 3, 0x1f_ffff, 0x15_5555, 12345] {
            let s = spread(x);
            for b in 0..BITS as u64 {
                assert_eq!((s >> (3 * b)) & 1, (x >> b) & 1, "{x:#x} bit {b}");
            }
            assert_eq!(s & !0x1249_2492_4924_9249, 0, "{x:#x}");
        }
    }

    /// A grid of points in a shuffled numbering and a strip of faces over it.
    fn shuffled_grid() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let n = 16u32;
        let id = |i: u32, j: u32| (i * n + j) * 37 % (n * n); // 37 is prime to 256
        let mut p = vec![DVec3::ZERO; (n * n) as usize];
        for i in 0..n {
            for j in 0..n {
                p[id(i, j) as usize] = DVec3::new(i as f64, j as f64, 0.5 * (i + j) as f64);
            }
        }
        let mut t = Vec::new();
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        t.reverse();
        (p, t)
    }

    #[test]
    fn the_sorted_copy_is_the_same_mesh_and_restore_undoes_it() {
        let (p, t) = shuffled_grid();
        let o = SpatialOrder::new(&p, &t);
        let (sp, st) = (o.positions(&p), o.triangles(&t));
        // The same triangles of points, in another numbering.
        let key = |p: &[DVec3], t: &[u32; 3]| t.map(|v| p[v as usize].to_array());
        let mut a: Vec<_> = t.iter().map(|x| key(&p, x)).collect();
        let mut b: Vec<_> = st.iter().map(|x| key(&sp, x)).collect();
        a.sort_by(|x, y| x.partial_cmp(y).unwrap());
        b.sort_by(|x, y| x.partial_cmp(y).unwrap());
        assert_eq!(a, b);
        assert_eq!(o.restore(&sp), p);
        // Sorted: along the curve, and the faces by their first vertex.
        let (lo, side) = (DVec3::ZERO, 15.0);
        let codes: Vec<u64> = sp.iter().map(|&q| morton(q, lo, side)).collect();
        assert!(codes.windows(2).all(|w| w[0] <= w[1]));
        let firsts: Vec<u32> = st.iter().map(|f| *f.iter().min().unwrap()).collect();
        assert!(firsts.windows(2).all(|w| w[0] <= w[1]));
        // Neighbours are closer in the sorted numbering than in the input's.
        let spread_of = |t: &[[u32; 3]]| -> u64 {
            t.iter()
                .map(|f| (f.iter().max().unwrap() - f.iter().min().unwrap()) as u64)
                .sum()
        };
        assert!(
            spread_of(&st) * 2 < spread_of(&t),
            "{} {}",
            spread_of(&st),
            spread_of(&t)
        );
    }

    #[test]
    fn rename_names_the_input_elements() {
        let (p, t) = shuffled_grid();
        let o = SpatialOrder::new(&p, &t);
        let (v, f) = (o.vertices[3], o.faces[5]);
        let e = o.rename(Error::new(
            Status::DidNotConverge,
            "vertex split 2 of 9 (vertex 3 out of vertex 999999): face 5 {:?}, vertex 3.",
        ));
        assert_eq!(
            e.message,
            format!(
                "vertex split 2 of 9 (vertex {v} out of vertex 999999): face {f} {{:?}}, vertex {v}."
            )
        );
        assert_eq!(e.status, Status::DidNotConverge);
    }
}
