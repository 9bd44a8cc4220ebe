//! Generated test meshes: subdivided icosahedra deformed into hard,
//! non-star-shaped forms, plus the smallest closed meshes, and long thin
//! capped tubes along a centre curve ([`tube`]: straight, bent, helix,
//! spiral; [`small_tubes`], [`large_tubes`]). Tests that must always run
//! (no `../shared`) use these; the CLI demo uses the starfish.
//! Everything here is deterministic.

use glam::DVec3;

/// A named generated mesh, outward wound unless the name says otherwise.
#[derive(Clone, Debug)]
pub struct Shape {
    pub name: &'static str,
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Whether radial projection from the centroid is valid (star-shaped).
    pub star_shaped: bool,
}

/// A regular icosahedron subdivided `level` times (4-to-1), on the unit sphere.
/// Vertex count: 10 * 4^level + 2.
pub fn icosphere(level: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<DVec3> = [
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
    let mut f: Vec<[u32; 3]> = vec![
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
    for _ in 0..level {
        let mut mid = std::collections::BTreeMap::new();
        let mut nf = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<DVec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                (p.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            nf.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    (p, f)
}

/// One 1-to-4 midpoint subdivision of any triangle mesh (new vertices at the
/// edge midpoints, appended to `positions`; the surface does not change).
/// The benchmarks use it to refine real meshes to 10^5..10^6 vertices.
pub fn subdivide(positions: &mut Vec<DVec3>, triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut keys: Vec<(u64, u32)> = Vec::with_capacity(3 * triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            keys.push((
                ((a.min(b) as u64) << 32) | a.max(b) as u64,
                (3 * f + i) as u32,
            ));
        }
    }
    keys.sort_unstable();
    let mut mid = vec![0u32; keys.len()];
    let mut i = 0;
    while i < keys.len() {
        let (a, b) = ((keys[i].0 >> 32) as u32, keys[i].0 as u32);
        let m = positions.len() as u32;
        positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
        while i < keys.len() && keys[i].0 == (((a as u64) << 32) | b as u64) {
            mid[keys[i].1 as usize] = m;
            i += 1;
        }
    }
    let mut out = Vec::with_capacity(4 * triangles.len());
    for (f, &[a, b, c]) in triangles.iter().enumerate() {
        let [ab, bc, ca] = [mid[3 * f], mid[3 * f + 1], mid[3 * f + 2]];
        out.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    out
}

/// Deterministic hash noise in [-1, 1].
fn noise(i: u64) -> f64 {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Five arms in the xy-plane, each twisted about its own axis and bent along
/// a spiral so that their tips are hidden from the centre.
pub fn twisted_starfish(level: u32) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let positions = sphere
        .iter()
        .map(|&s| {
            let phi = s.y.atan2(s.x);
            let flat = 1.0 - s.z * s.z; // 1 on the equator
            let arm = (0.5 + 0.5 * (5.0 * phi).cos()).powi(4) * flat.powi(2);
            let r = 1.0 + 2.2 * arm;
            let mut p = DVec3::new(s.x * r, s.y * r, s.z * (0.45 + 0.15 * arm));
            // bend: rotate about z by an angle growing with the distance from the axis
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            let bend = 0.9 * (rho - 1.0).max(0.0).powi(2);
            let (sb, cb) = bend.sin_cos();
            p = DVec3::new(cb * p.x - sb * p.y, sb * p.x + cb * p.y, p.z);
            // lift the tips out of plane, alternately up and down, to add twist
            p.z += 0.35 * (rho - 1.0).max(0.0) * (5.0 * phi).sin();
            p
        })
        .collect();
    Shape {
        name: "twisted-starfish",
        positions,
        triangles,
        star_shaped: false,
    }
}

/// Two balls joined by a thin waist, bent into a U so the balls face each other.
pub fn bent_dumbbell(level: u32) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let positions = sphere
        .iter()
        .map(|&s| {
            // along z: balls around z = +-0.6, a waist of 15% in between
            let z = s.z;
            let ball = (1.0 - ((z.abs() - 0.6) / 0.4).powi(2)).max(0.0).sqrt();
            let rad = 0.15 + 0.85 * ball;
            let p = DVec3::new(s.x * rad * 0.5, s.y * rad * 0.5, z * 2.0);
            // bend about the y axis: z in [-2, 2] onto an arc of 270 degrees
            let angle = p.z / 2.0 * 2.35;
            let radius = 1.1 + p.x;
            DVec3::new(radius * angle.cos() - 1.1, p.y, radius * angle.sin())
        })
        .collect();
    Shape {
        name: "bent-dumbbell",
        positions,
        triangles,
        star_shaped: false,
    }
}

/// A bumpy blob with deterministic noise on every vertex.
pub fn noisy_blob(level: u32) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let positions = sphere
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let bumps = 0.18 * (5.0 * s.x).sin() * (4.0 * s.y).cos()
                + 0.12 * (6.0 * s.z + 1.0).sin() * (3.0 * s.x).cos();
            let r = 1.0 + bumps + 0.02 * noise(i as u64);
            s * r
        })
        .collect();
    Shape {
        name: "noisy-blob",
        positions,
        triangles,
        star_shaped: true,
    }
}

/// An ellipsoid (3 : 1 : 0.4) sampled very irregularly: vertices crowd
/// toward one pole, so many faces are slivers.
pub fn irregular_ellipsoid(level: u32) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let positions = sphere
        .iter()
        .map(|&s| {
            // squeeze latitudes toward z = 1: z' = 1 - 2 ((1 - z) / 2)^2.5
            let h = ((1.0 - s.z) / 2.0).clamp(0.0, 1.0);
            let z = 1.0 - 2.0 * h.powf(2.5);
            let rxy = (1.0 - z * z).max(0.0).sqrt();
            let rho = (s.x * s.x + s.y * s.y).sqrt();
            let (x, y) = if rho > 0.0 {
                (s.x / rho * rxy, s.y / rho * rxy)
            } else {
                (0.0, 0.0)
            };
            DVec3::new(3.0 * x, y, 0.4 * z)
        })
        .collect();
    Shape {
        name: "irregular-ellipsoid",
        positions,
        triangles,
        star_shaped: true,
    }
}

pub fn tetrahedron() -> Shape {
    let positions = vec![
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
    ];
    let triangles = vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
    Shape {
        name: "tetrahedron",
        positions,
        triangles,
        star_shaped: true,
    }
}

pub fn cube() -> Shape {
    let positions = (0..8)
        .map(|i| {
            DVec3::new(
                (i & 1) as f64 * 2.0 - 1.0,
                ((i >> 1) & 1) as f64 * 2.0 - 1.0,
                ((i >> 2) & 1) as f64 * 2.0 - 1.0,
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Shape {
        name: "cube",
        positions,
        triangles,
        star_shaped: true,
    }
}

/// A shape with every face reversed: wound inward (negative volume).
pub fn inward(mut s: Shape) -> Shape {
    for t in &mut s.triangles {
        t.swap(1, 2);
    }
    s.name = match s.name {
        "noisy-blob" => "noisy-blob-inward",
        "twisted-starfish" => "twisted-starfish-inward",
        _ => "inward",
    };
    s
}

/// The fixture of generated hard shapes that the tests always run.
pub fn hard_shapes() -> Vec<Shape> {
    vec![
        twisted_starfish(4),
        bent_dumbbell(4),
        noisy_blob(4),
        irregular_ellipsoid(4),
        tetrahedron(),
        cube(),
        inward(twisted_starfish(3)),
    ]
}

/// A hedgehog: an icosphere of `level` with up to `spikes` long thin spikes,
/// each a vertex pushed out to radius `1 + length` (its ring stays on the
/// sphere, so each spike is a cone about `length / ring radius` times longer
/// than wide). The spiked vertices share no neighbour, chosen in index
/// order among those at least 3 rings apart; star-shaped.
pub fn hedgehog(level: u32, spikes: usize, length: f64) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let n = sphere.len();
    let faces = crate::adjacency::VertexFaces::new(n, &triangles);
    let nb = crate::adjacency::Neighbours::new(&faces, &triangles);
    // Blocked: within 2 rings of a spike.
    let mut blocked = vec![false; n];
    let mut positions = sphere.clone();
    let mut count = 0;
    for v in 0..n as u32 {
        if count == spikes {
            break;
        }
        if blocked[v as usize] {
            continue;
        }
        positions[v as usize] = sphere[v as usize] * (1.0 + length);
        count += 1;
        blocked[v as usize] = true;
        for &u in nb.of(v) {
            blocked[u as usize] = true;
            for &w in nb.of(u) {
                blocked[w as usize] = true;
            }
        }
    }
    Shape {
        name: "hedgehog",
        positions,
        triangles,
        star_shaped: true,
    }
}

/// An icosphere of `level` with triangle areas over many orders of
/// magnitude: a Mobius transformation of the sphere (stereographic
/// projection from the south pole, the plane scaled by `zoom`, back)
/// crowds the vertices toward the north pole. The faces there shrink with
/// `zoom` while those near the south pole cannot grow past the sphere: at
/// level 5 the areas span 1.8e8 at `zoom` 10^3, 1.9e9 at 10^4, and more
/// than 10^12 at 10^7 (a test checks it). Convex, every face well shaped
/// (angles are kept).
pub fn graded_sphere(level: u32, zoom: f64) -> Shape {
    let (sphere, triangles) = icosphere(level);
    let positions = sphere
        .iter()
        .map(|&p| {
            // Projection from the south pole (0, 0, -1) onto the plane z = 0.
            let d = 1.0 + p.z;
            if d <= 0.0 {
                return p;
            }
            let (x, y) = (zoom * p.x / d, zoom * p.y / d);
            let r2 = x * x + y * y;
            DVec3::new(2.0 * x, 2.0 * y, 1.0 - r2) / (1.0 + r2)
        })
        .collect();
    Shape {
        name: "graded-sphere",
        positions,
        triangles,
        star_shaped: true,
    }
}

/// Shapes that stress time, not validity (`cli/examples/stress_bench.rs`
/// maps them and prints each one's time against its bound): a hedgehog
/// with hundreds of long thin spikes, triangle areas spanning 10^12, a
/// cylinder 10^4 times longer than wide and a tight flat spiral.
pub fn stress_shapes() -> Vec<Shape> {
    let tubes = large_tubes();
    vec![
        hedgehog(5, 300, 3.0),
        graded_sphere(5, 1e7),
        tubes[0].shape.clone(),
        tubes[3].shape.clone(),
    ]
}

// ---------------------------------------------------------------------------
// Tubes: long thin capped cylinders along a centre curve.

/// The centre curve of a [`tube`]. Every curve is sampled by arc length, so
/// the rings of a tube are evenly spaced along it whatever its speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Curve {
    /// A straight segment of this length along +x.
    Straight { length: f64 },
    /// A hairpin in the xy-plane: a leg along +x, a half circle of
    /// `bend_radius` about (leg, bend_radius), and a leg back along -x at
    /// y = 2 bend_radius.
    UBend { leg: f64, bend_radius: f64 },
    /// A helix about z: coil radius `radius`, rise `pitch` per turn.
    Helix { radius: f64, pitch: f64, turns: f64 },
    /// A flat Archimedean spiral in the xy-plane, rho = inner + pitch theta / 2 pi,
    /// theta from 0 to 2 pi turns: adjacent turns' centre lines are `pitch` apart.
    Spiral { inner: f64, pitch: f64, turns: f64 },
}

impl Curve {
    /// The point at parameter `t` in [0, 1] (not arc length in general).
    pub fn point(&self, t: f64) -> DVec3 {
        use std::f64::consts::{PI, TAU};
        match *self {
            Curve::Straight { length } => DVec3::new(t * length, 0.0, 0.0),
            Curve::UBend { leg, bend_radius } => {
                // arc length, then the piece it falls in
                let total = 2.0 * leg + PI * bend_radius;
                let s = t * total;
                if s <= leg {
                    DVec3::new(s, 0.0, 0.0)
                } else if s <= leg + PI * bend_radius {
                    let a = (s - leg) / bend_radius - PI / 2.0;
                    DVec3::new(
                        leg + bend_radius * a.cos(),
                        bend_radius + bend_radius * a.sin(),
                        0.0,
                    )
                } else {
                    let back = s - leg - PI * bend_radius;
                    DVec3::new(leg - back, 2.0 * bend_radius, 0.0)
                }
            }
            Curve::Helix {
                radius,
                pitch,
                turns,
            } => {
                let a = TAU * turns * t;
                DVec3::new(radius * a.cos(), radius * a.sin(), pitch * turns * t)
            }
            Curve::Spiral {
                inner,
                pitch,
                turns,
            } => {
                let a = TAU * turns * t;
                let rho = inner + pitch * turns * t;
                DVec3::new(rho * a.cos(), rho * a.sin(), 0.0)
            }
        }
    }
}

/// A generated tube and where each vertex sits along it.
#[derive(Clone, Debug)]
pub struct Tube {
    pub shape: Shape,
    /// Rings of `segments` vertices each, evenly spaced along the centre curve.
    pub rings: u32,
    pub segments: u32,
    pub radius: f64,
    /// Length of the centre curve from the first ring to the last (the caps
    /// add `radius` at each end).
    pub length: f64,
}

impl Tube {
    /// The ring (0 .. rings) of vertex `v`: the pole of the start cap counts
    /// as ring 0 and the pole of the end cap as the last ring.
    pub fn ring_of(&self, v: u32) -> u32 {
        if v == 0 {
            0
        } else {
            ((v - 1) / self.segments).min(self.rings - 1)
        }
    }

    /// The tube cut into `N` slices of equal numbers of rings (a face
    /// belongs to the slice of the lowest ring it touches; the cap fans to
    /// the end slices): each slice's share of the input area and of the
    /// sphere (spherical areas of its faces under `sphere`, over their sum).
    /// A slice whose sphere share is far below its input share is crushed.
    pub fn slice_shares<const N: usize>(&self, sphere: &[DVec3]) -> ([f64; N], [f64; N]) {
        let s = &self.shape;
        let (mut input, mut image) = ([0.0; N], [0.0; N]);
        for tri in &s.triangles {
            let ring = tri.iter().map(|&v| self.ring_of(v)).min().unwrap_or(0) as usize;
            let slice = (ring * N / self.rings as usize).min(N - 1);
            let [a, b, c] = tri.map(|v| s.positions[v as usize]);
            input[slice] += 0.5 * (b - a).cross(c - a).length();
            let [p, q, r] = tri.map(|v| sphere[v as usize]);
            image[slice] += crate::visibility::spherical_area(p, q, r);
        }
        let (ti, ts): (f64, f64) = (input.iter().sum(), image.iter().sum());
        (input.map(|x| x / ti), image.map(|x| x / ts))
    }
}

/// A closed tube of radius `radius` around `curve`: `rings` circles of
/// `segments` vertices, evenly spaced along the curve's arc length and framed
/// by a rotation-minimizing frame (double reflection; for a curve in the
/// xy-plane the frame's normal is +z throughout), and a cone cap at each end:
/// a fan to a pole vertex `radius` beyond the end along the tangent.
///
/// Vertices: the start pole (index 0), ring k's vertex j at 1 + k segments + j,
/// then the end pole: `rings * segments + 2` vertices and
/// `2 * rings * segments` faces, outward wound, genus 0. The curve must keep
/// its curvature radius above `radius` and distant parts more than
/// `2 radius` apart, or the surface intersects itself.
pub fn tube(name: &'static str, curve: Curve, rings: u32, segments: u32, radius: f64) -> Tube {
    assert!(
        rings >= 2 && segments >= 3,
        "a tube needs 2 rings of 3 vertices"
    );
    // Arc length of a dense sampling, then each ring's parameter by inversion.
    let dense = (64 * rings as usize).max(4096);
    let mut cumulative = Vec::with_capacity(dense + 1);
    let mut prev = curve.point(0.0);
    let mut s = 0.0;
    cumulative.push(0.0);
    for i in 1..=dense {
        let p = curve.point(i as f64 / dense as f64);
        s += (p - prev).length();
        cumulative.push(s);
        prev = p;
    }
    let length = s;
    let params: Vec<f64> = (0..rings)
        .map(|k| {
            let target = length * k as f64 / (rings - 1) as f64;
            let i = cumulative.partition_point(|&c| c < target).clamp(1, dense);
            let (c0, c1) = (cumulative[i - 1], cumulative[i]);
            let f = if c1 > c0 {
                (target - c0) / (c1 - c0)
            } else {
                0.0
            };
            ((i - 1) as f64 + f) / dense as f64
        })
        .collect();
    let tangent = |t: f64| {
        let h = 1e-7;
        (curve.point((t + h).min(1.0)) - curve.point((t - h).max(0.0))).normalize()
    };
    let centres: Vec<DVec3> = params.iter().map(|&t| curve.point(t)).collect();
    let tangents: Vec<DVec3> = params.iter().map(|&t| tangent(t)).collect();

    // Rotation-minimizing frame (Wang, Juettler, Zheng & Liu 2008).
    let t0 = tangents[0];
    let mut n = DVec3::Z - t0 * t0.dot(DVec3::Z);
    if n.length_squared() < 1e-12 {
        n = DVec3::Y - t0 * t0.dot(DVec3::Y);
    }
    let mut normals = vec![n.normalize()];
    for k in 0..rings as usize - 1 {
        let v1 = centres[k + 1] - centres[k];
        let c1 = v1.length_squared();
        let r = normals[k];
        let rl = r - v1 * (2.0 / c1 * v1.dot(r));
        let tl = tangents[k] - v1 * (2.0 / c1 * v1.dot(tangents[k]));
        let v2 = tangents[k + 1] - tl;
        let c2 = v2.length_squared();
        let next = if c2 > 1e-30 {
            rl - v2 * (2.0 / c2 * v2.dot(rl))
        } else {
            rl
        };
        // remove the drift of rounding: exactly perpendicular, unit
        let t1 = tangents[k + 1];
        normals.push((next - t1 * t1.dot(next)).normalize());
    }

    let (r, seg) = (rings as usize, segments as usize);
    let mut positions = Vec::with_capacity(r * seg + 2);
    positions.push(centres[0] - tangents[0] * radius);
    for k in 0..r {
        let (t, nk) = (tangents[k], normals[k]);
        let bk = t.cross(nk);
        for j in 0..seg {
            let (sp, cp) = (std::f64::consts::TAU * j as f64 / seg as f64).sin_cos();
            positions.push(centres[k] + (nk * cp + bk * sp) * radius);
        }
    }
    positions.push(centres[r - 1] + tangents[r - 1] * radius);

    let at = |k: usize, j: usize| (1 + k * seg + j % seg) as u32;
    let end = (r * seg + 1) as u32;
    let mut triangles = Vec::with_capacity(2 * r * seg);
    for j in 0..seg {
        triangles.push([0, at(0, j + 1), at(0, j)]);
    }
    for k in 0..r - 1 {
        for j in 0..seg {
            let (a, b, c, d) = (at(k, j), at(k, j + 1), at(k + 1, j), at(k + 1, j + 1));
            triangles.push([a, b, c]);
            triangles.push([b, d, c]);
        }
    }
    for j in 0..seg {
        triangles.push([end, at(r - 1, j), at(r - 1, j + 1)]);
    }
    Tube {
        shape: Shape {
            name,
            positions,
            triangles,
            star_shaped: matches!(curve, Curve::Straight { .. }),
        },
        rings,
        segments,
        radius,
        length,
    }
}

/// A straight capped tube of diameter 1 whose length (caps included) is
/// `aspect` diameters. Named after the aspect when it is 10, 10^2, 10^3 or
/// 10^4 ("straight-tube-1e3"), "straight-tube" otherwise.
pub fn straight_tube(aspect: f64, rings: u32, segments: u32) -> Tube {
    assert!(
        aspect > 1.0,
        "aspect {aspect}: the caps alone are 1 diameter long"
    );
    let name = match aspect {
        10.0 => "straight-tube-1e1",
        100.0 => "straight-tube-1e2",
        1000.0 => "straight-tube-1e3",
        10000.0 => "straight-tube-1e4",
        _ => "straight-tube",
    };
    tube(
        name,
        Curve::Straight {
            length: aspect - 1.0,
        },
        rings,
        segments,
        0.5,
    )
}

/// A tube of diameter 1 bent into a tight U: two legs 1 diameter apart
/// (bend radius 1, i.e. 2 tube radii, at the centre line), `length` along
/// the centre curve in all.
pub fn bent_tube(length: f64, rings: u32, segments: u32) -> Tube {
    let bend_radius = 1.0;
    let leg = (length - std::f64::consts::PI * bend_radius) / 2.0;
    assert!(leg > 0.0, "length {length} is shorter than the bend");
    tube(
        "bent-tube",
        Curve::UBend { leg, bend_radius },
        rings,
        segments,
        0.5,
    )
}

/// A tube of diameter 1 coiled into a helix of coil radius 1.5 and pitch 1.5
/// (coils 0.5 apart), `length` along the centre curve.
pub fn helix_tube(length: f64, rings: u32, segments: u32) -> Tube {
    let (radius, pitch) = (1.5, 1.5);
    let per_turn = (std::f64::consts::TAU * radius).hypot(pitch);
    tube(
        "helix-tube",
        Curve::Helix {
            radius,
            pitch,
            turns: length / per_turn,
        },
        rings,
        segments,
        0.5,
    )
}

/// A tube of diameter 1 wound into a tight flat spiral of `turns` turns:
/// the innermost centre line at radius 1.5 (3 tube radii), adjacent turns'
/// centre lines 1.25 apart (the surfaces 0.25 apart).
pub fn spiral_tube(turns: f64, rings: u32, segments: u32) -> Tube {
    tube(
        "spiral-tube",
        Curve::Spiral {
            inner: 1.5,
            pitch: 1.25,
            turns,
        },
        rings,
        segments,
        0.5,
    )
}

/// Small tubes (3,000 to 4,100 vertices) that the tests always run: the
/// 10^3 straight tube has the same thin triangles as the large 10^4 one.
pub fn small_tubes() -> Vec<Tube> {
    vec![
        straight_tube(100.0, 200, 16),
        straight_tube(1000.0, 200, 16),
        bent_tube(100.0, 200, 16),
        helix_tube(120.0, 240, 16),
        spiral_tube(5.0, 250, 16),
    ]
}

/// Large tubes (32,002 to 36,002 vertices): aspect 10^4 and 10^3 straight,
/// a U bend 10^3 long, a flat spiral of 16 turns (about 1150 diameters long).
pub fn large_tubes() -> Vec<Tube> {
    vec![
        straight_tube(10000.0, 2000, 16),
        straight_tube(1000.0, 2000, 16),
        bent_tube(1000.0, 2000, 16),
        spiral_tube(16.0, 2250, 16),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Mesh, ValidateOptions};

    #[test]
    fn subdivide_refines_1_to_4_and_keeps_the_mesh_valid() {
        let s = noisy_blob(1);
        let mut p = s.positions.clone();
        let t = subdivide(&mut p, &s.triangles);
        assert_eq!((p.len(), t.len()), (162, 320));
        let m = Mesh::new(p.clone(), t, &ValidateOptions::default()).unwrap();
        assert_eq!(m.edge_count(), 480);
        // every new vertex is the midpoint of an old edge
        for q in &p[s.positions.len()..] {
            let on_edge = s.triangles.iter().any(|f| {
                (0..3).any(|i| {
                    ((s.positions[f[i] as usize] + s.positions[f[(i + 1) % 3] as usize]) * 0.5 - *q)
                        .length()
                        == 0.0
                })
            });
            assert!(on_edge);
        }
    }

    #[test]
    fn the_stress_shapes_are_valid_and_as_described() {
        let h = hedgehog(5, 300, 3.0);
        let spikes = h.positions.iter().filter(|p| p.length() > 3.9).count();
        assert_eq!(spikes, 300, "spikes");
        let g = graded_sphere(5, 1e7);
        let areas: Vec<f64> = g
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| g.positions[v as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .collect();
        let (lo, hi) = areas
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &a| (l.min(a), h.max(a)));
        assert!(hi / lo > 1e12, "areas span {:e}", hi / lo);
        for s in stress_shapes() {
            Mesh::new(
                s.positions.clone(),
                s.triangles.clone(),
                &ValidateOptions::default(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", s.name));
        }
    }

    #[test]
    fn every_shape_is_valid() {
        for s in hard_shapes() {
            let m = Mesh::new(
                s.positions.clone(),
                s.triangles.clone(),
                &ValidateOptions::default(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", s.name));
            let expect = if s.name.ends_with("inward") { -1 } else { 1 };
            assert_eq!(m.orientation(), expect, "{}", s.name);
        }
    }

    /// Every tube is a valid outward mesh with the expected counts, no two
    /// vertices coincide, and distant parts of the tube stay apart: ring
    /// centres more than 4 radii apart along the curve are at least 2.2 radii
    /// apart in space (so the surfaces, 2 radii apart at contact, do not touch).
    fn check_tube(t: &Tube) {
        let s = &t.shape;
        let (r, seg) = (t.rings as usize, t.segments as usize);
        assert_eq!(s.positions.len(), r * seg + 2, "{}", s.name);
        assert_eq!(s.triangles.len(), 2 * r * seg, "{}", s.name);
        let m = Mesh::new(
            s.positions.clone(),
            s.triangles.clone(),
            &ValidateOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", s.name));
        assert_eq!(m.orientation(), 1, "{}", s.name);
        assert_eq!(m.edge_count(), 3 * r * seg, "{}", s.name);
        let mut keys: Vec<[u64; 3]> = s
            .positions
            .iter()
            .map(|p| p.to_array().map(f64::to_bits))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(
            keys.len(),
            s.positions.len(),
            "{}: duplicate vertices",
            s.name
        );
        // ring centres (mean of the ring's vertices) and the rings' spacing
        let centres: Vec<DVec3> = (0..r)
            .map(|k| {
                s.positions[1 + k * seg..1 + (k + 1) * seg]
                    .iter()
                    .sum::<DVec3>()
                    / seg as f64
            })
            .collect();
        let step = t.length / (r - 1) as f64;
        for k in 0..r - 1 {
            let d = (centres[k + 1] - centres[k]).length();
            // chords of the bends are a little shorter than the arcs
            assert!(
                d <= 1.001 * step && d >= 0.98 * step,
                "{}: ring {k} step {d} vs {step}",
                s.name
            );
        }
        let far = (4.0 * t.radius / step).ceil() as usize;
        for a in 0..r {
            for b in a + far..r {
                let d = (centres[a] - centres[b]).length();
                assert!(
                    d >= 2.2 * t.radius,
                    "{}: rings {a} and {b} are {d} apart (radius {})",
                    s.name,
                    t.radius
                );
            }
        }
        // every vertex at the radius from its ring centre
        for k in 0..r {
            for j in 0..seg {
                let d = (s.positions[1 + k * seg + j] - centres[k]).length();
                assert!(
                    (d - t.radius).abs() <= 1e-9 * t.length.max(1.0),
                    "{}",
                    s.name
                );
            }
        }
        assert_eq!(t.ring_of(0), 0);
        assert_eq!(t.ring_of((r * seg + 1) as u32), t.rings - 1);
        assert_eq!(t.ring_of((1 + seg) as u32), 1);
    }

    #[test]
    fn small_tubes_are_valid() {
        let tubes = small_tubes();
        let counts: Vec<(&str, usize)> = tubes
            .iter()
            .map(|t| (t.shape.name, t.shape.positions.len()))
            .collect();
        assert_eq!(
            counts,
            [
                ("straight-tube-1e2", 3202),
                ("straight-tube-1e3", 3202),
                ("bent-tube", 3202),
                ("helix-tube", 3842),
                ("spiral-tube", 4002),
            ]
        );
        for t in &tubes {
            check_tube(t);
        }
        // the aspect is what the name says: length with caps over diameter
        let t = &tubes[1];
        let xs = t.shape.positions.iter().map(|p| p.x);
        let len = xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min);
        assert!((len - 1000.0).abs() < 1e-9, "{len}");
    }

    #[test]
    fn large_tubes_are_valid() {
        let tubes = large_tubes();
        let counts: Vec<(&str, usize)> = tubes
            .iter()
            .map(|t| (t.shape.name, t.shape.positions.len()))
            .collect();
        assert_eq!(
            counts,
            [
                ("straight-tube-1e4", 32002),
                ("straight-tube-1e3", 32002),
                ("bent-tube", 32002),
                ("spiral-tube", 36002),
            ]
        );
        for t in &tubes {
            check_tube(t);
        }
    }

    #[test]
    fn spiral_is_flat_and_tight() {
        let t = spiral_tube(5.0, 250, 16);
        let zmax = t
            .shape
            .positions
            .iter()
            .map(|p| p.z.abs())
            .fold(0.0, f64::max);
        assert!((zmax - 0.5).abs() < 1e-12, "{zmax}");
        // a point and the point one turn further out are 1.25 apart (radially)
        let c = Curve::Spiral {
            inner: 1.5,
            pitch: 1.25,
            turns: 5.0,
        };
        let d = (c.point(0.4) - c.point(0.6)).length();
        assert!((d - 1.25).abs() < 1e-12, "{d}");
    }
}
