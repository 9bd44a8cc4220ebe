//! The state of one run: the input and its adjacency, the progressive
//! mesh being collapsed, the clusters and their assignment to coarse faces,
//! and the scratch of one evaluation.

use super::*;

/// One run, in groups: the driver ([`super::collapse`]) holds them all and
/// lends each function the ones it uses.
pub(super) struct State<'a> {
    pub(super) inp: Input<'a>,
    pub(super) mesh: CoarseMesh,
    pub(super) quad: Vec<Quadric>,
    pub(super) queue: Queue,
    pub(super) link: LinkMarks,
    pub(super) parked: Parked,
    pub(super) max_d: f64,
    pub(super) stats: SimplifyStats,
    pub(super) clusters: Clusters,
    pub(super) filing: Filing,
    pub(super) scratch: Scratch,
}

/// Scratch marks of the link condition.
pub(super) struct LinkMarks {
    pub(super) nstamp: Vec<u32>,
    pub(super) nclock: u32,
}

/// The refused edges waiting for a change of their neighbourhood, listed
/// at both ends: the lists of the vertices that have one, by vertex (a
/// few percent of the vertices have any; a list header per vertex was 24
/// bytes each, 19 MB at 800k vertices), and a flag per vertex.
pub(super) struct Parked {
    pub(super) lists: HashMap<u32, Vec<u32>>,
    pub(super) has_parked: Vec<bool>,
}

/// The input mesh and its adjacency (compressed rows), read-only during the run.
pub(super) struct Input<'a> {
    pub(super) input: &'a [DVec3],
    pub(super) itris: &'a [[u32; 3]],
    /// The input triangles around each input vertex (their corners after
    /// the vertex are its neighbours: [`Input::neighbours`]).
    pub(super) vt: VertexFaces,
    /// Per input triangle: largest distance of one of its points to its nearest corner.
    pub(super) rho: Vec<f64>,
}

/// The progressive mesh being collapsed and the positions of its vertices
/// (indexed by original vertex id).
pub(super) struct CoarseMesh {
    pub(super) pm: ProgressiveMesh,
    pub(super) pos: Vec<DVec3>,
}

/// The coarse faces as they would be after the evaluated collapse: the new
/// faces and those just outside them from the scratch of the evaluation,
/// the others as they are (all of them as they are when nothing is being
/// evaluated, the stamps being stale).
#[derive(Clone, Copy)]
pub(super) struct FacesAfter<'a> {
    pub(super) mesh: &'a CoarseMesh,
    pub(super) fd: &'a [FaceData],
    pub(super) scratch: &'a Scratch,
}

/// Input vertices grouped in clusters (grid cells of side `CLUSTER_CELL * max_d`): a
/// cluster has a centre, a radius `crad` (largest distance of a member to the centre), a
/// representative member and `csig` = max over members of (distance to the centre + rho_v).
pub(super) struct Clusters {
    pub(super) cl: Vec<u32>,
    pub(super) cmem_off: Vec<u32>,
    pub(super) cmem: Vec<u32>,
    pub(super) ccenter: Vec<DVec3>,
    pub(super) crad: Vec<f64>,
    pub(super) csig: Vec<f64>,
    pub(super) crep: Vec<u32>,
}

/// The input-to-simplified bound's filing of clusters and input triangles under coarse
/// faces ("lazy drift", see [`super::input_bound`]): the bound of the centre of cluster C
/// is `ebase[C] + acc[assign[C]]`, that of a member p the same plus |p - centre of C|.
pub(super) struct Filing {
    pub(super) assign: Vec<u32>,
    pub(super) ebase: Vec<f64>,
    /// C is "L-good" when `bound + csig[C] <= max_d`: then every input
    /// triangle whose corners are all in L-good clusters is within `max_d`
    /// by the Lipschitz bound.
    pub(super) lgood: Vec<bool>,
    pub(super) next: Vec<u32>,
    /// Per coarse face, together (one cache line per face visited; see [`FaceData`]).
    pub(super) fd: Vec<FaceData>,
    // Input triangles certified by convexity on one face (`NONE`: by the
    // Lipschitz bound of their L-good corners), with base `tbase`.
    pub(super) tassign: Vec<u32>,
    pub(super) tbase: Vec<f64>,
    pub(super) tnext: Vec<u32>,
    pub(super) tstamp: Vec<u32>,
}

/// Buffers of one evaluation of a candidate collapse (reused from one to the next).
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) stamp: u32,
    pub(super) vstamp: Vec<u32>,
    pub(super) vslot: Vec<u32>,
    pub(super) rfaces: Vec<u32>,
    pub(super) rtri: Vec<[u32; 3]>,
    pub(super) rgeom: Vec<Geom>,
    pub(super) dead: [u32; 2],
    pub(super) outer: Vec<u32>,
    pub(super) ogeom: Vec<Geom>,
    pub(super) outer_ready: bool,
    pub(super) racc: Vec<f64>,
    pub(super) refresh: Vec<bool>,
    pub(super) rbound: Vec<f64>,
    pub(super) aff: Vec<u32>,
    pub(super) aff_rep: Vec<u32>,
    pub(super) tface: Vec<u32>,
    pub(super) tdist: Vec<f64>,
    pub(super) tgood: Vec<bool>,
    pub(super) taff: Vec<u32>,
    pub(super) ttface: Vec<u32>,
    pub(super) ttval: Vec<f64>,
    pub(super) bucket_off: Vec<u32>,
    pub(super) bucket: Vec<u32>,
    pub(super) nbr: Vec<u32>,
    pub(super) stack: Vec<([DVec3; 3], u8, u32)>,
}

/// The data of one coarse face that the loop reads and writes together.
#[derive(Clone, Copy, Debug)]
pub(super) struct FaceData {
    /// The accumulated displacement of its corners since its bases were
    /// computed, and the largest base filed under it (an L-good vertex's
    /// plus its `rho_v`, another vertex's, a certified triangle's): all of
    /// them stay valid while `top + acc <= max_d`.
    pub(super) acc: f64,
    pub(super) top: f64,
    /// The simplified-to-input bound certified for it when it was last
    /// changed (0 for an input face: it is part of the input), negated when
    /// some pieces were accepted on their sample alone.
    pub(super) fbound: f64,
    /// First cluster and first input triangle filed under it (lists through
    /// `next` and `tnext`).
    pub(super) head: u32,
    pub(super) thead: u32,
    /// Scratch of one evaluation: `fslot` is valid when `fstamp == stamp`.
    pub(super) fstamp: u32,
    pub(super) fslot: u32,
}

pub(super) const OUTER_BIT: u32 = 1 << 31;
pub(super) const DEAD_SLOT: u32 = u32::MAX;

/// What the checks of one candidate collapse found (the first failure).
pub(super) enum Verdict {
    Ok,
    /// A face around the new position turns its normal too far (a fold).
    Fold,
    /// A new face is a sliver worse than the worst one it replaces.
    Quality,
    /// The input-to-simplified bound would exceed `max_distance` ([`super::input_bound`]).
    InputTooFar,
    /// The simplified-to-input bound would ([`super::simplified_bound`]).
    SimplifiedTooFar,
}
