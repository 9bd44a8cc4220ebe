//! Concurrency stress (issue 11): 16 threads call `spherize_map`,
//! `spherize_validate`, `spherize_measure` and `spherize_simplify` through
//! the C ABI on different meshes at once, with different thread counts, some
//! cancelled through the progress callback, for a bounded time. Every result
//! must be bit-identical to the same call run alone, and every cancelled call
//! `SPHERIZE_CANCELLED` with a message saying so (the last error is per
//! thread).
//!
//! The suite runs it for a few seconds; the long run is
//! `SPHERIZE_STRESS_SECONDS=600 cargo test --release --test concurrency -- --nocapture`.

use std::ffi::{c_int, c_void};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use spherize::Status;
use spherize::ffi::*;
use spherize::shapes;

struct MeshData {
    name: String,
    p: Vec<f64>,
    t: Vec<u32>,
    nv: usize,
    nt: usize,
}

fn flat(name: &str, s: &shapes::Shape) -> MeshData {
    MeshData {
        name: name.to_string(),
        p: s.positions.iter().flat_map(|q| q.to_array()).collect(),
        t: s.triangles.iter().flatten().copied().collect(),
        nv: s.positions.len(),
        nt: s.triangles.len(),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Map,
    Validate,
    Measure,
    Simplify,
}

/// One call: which mesh, what, on how many optimizer threads, and the
/// progress call at which the callback asks to stop (0: never).
#[derive(Clone, Copy, Debug)]
struct Job {
    mesh: usize,
    op: Op,
    threads: u32,
    stop_at: u32,
}

struct Counter {
    calls: u32,
    stop_at: u32,
}

unsafe extern "C" fn on_progress(_fraction: f64, _stage: u32, user_data: *mut c_void) -> c_int {
    // SAFETY: user_data is the &mut Counter of the running call.
    let c = unsafe { &mut *(user_data as *mut Counter) };
    c.calls += 1;
    (c.stop_at != 0 && c.calls >= c.stop_at) as c_int
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn last_error() -> String {
    let mut buf = vec![0u8; 4096];
    let n = unsafe { spherize_last_error_message(buf.as_mut_ptr() as *mut _, buf.len()) };
    buf.truncate(n.min(buf.len() - 1));
    String::from_utf8_lossy(&buf).into_owned()
}

/// The outcome of a call: its status, a fingerprint of everything it wrote
/// (bit patterns; the report without its timings), and how many times it
/// called the progress callback.
#[derive(Clone, Debug, PartialEq)]
struct Outcome {
    status: Status,
    fingerprint: Vec<u64>,
    progress_calls: u32,
    message: String,
}

fn run(job: Job, m: &MeshData, sphere: &[f64]) -> Outcome {
    let mut counter = Counter {
        calls: 0,
        stop_at: job.stop_at,
    };
    let mut o = std::mem::MaybeUninit::<spherize_options>::zeroed();
    let st = unsafe { spherize_options_init(o.as_mut_ptr(), size_of::<spherize_options>()) };
    assert_eq!(st, Status::Ok);
    // SAFETY: initialized by spherize_options_init (and zeroed before).
    let mut o = unsafe { o.assume_init() };
    o.threads = job.threads;
    o.progress = Some(on_progress);
    o.user_data = &mut counter as *mut Counter as *mut c_void;
    let mut fingerprint = Vec::new();
    let status = unsafe {
        match job.op {
            Op::Map => {
                let mut out = vec![0.0f64; 3 * m.nv];
                let mut r = spherize_report {
                    struct_size: size_of::<spherize_report>(),
                    ..Default::default()
                };
                let s = spherize_map(
                    m.p.as_ptr(),
                    0,
                    m.nv,
                    m.t.as_ptr(),
                    m.nt,
                    &o,
                    out.as_mut_ptr(),
                    &mut r,
                );
                r.time_validate = 0.0;
                r.time_normalize = 0.0;
                r.time_simplify = 0.0;
                r.time_flatten = 0.0;
                r.time_project = 0.0;
                r.time_reinsert = 0.0;
                r.time_relax = 0.0;
                r.time_certify = 0.0;
                r.time_total = 0.0;
                fingerprint = bits(&out);
                fingerprint.extend(format!("{r:?}").bytes().map(u64::from));
                s
            }
            Op::Validate => {
                let (mut orientation, mut unreferenced) = (0i32, 0usize);
                let s = spherize_validate(
                    m.p.as_ptr(),
                    0,
                    m.nv,
                    m.t.as_ptr(),
                    m.nt,
                    &o,
                    &mut orientation,
                    &mut unreferenced,
                );
                fingerprint = vec![orientation as u64, unreferenced as u64];
                s
            }
            Op::Measure => {
                let mut d = spherize_distortion {
                    struct_size: size_of::<spherize_distortion>(),
                    ..Default::default()
                };
                let s = spherize_measure(
                    m.p.as_ptr(),
                    0,
                    m.nv,
                    m.t.as_ptr(),
                    m.nt,
                    sphere.as_ptr(),
                    0,
                    &mut d,
                );
                fingerprint.extend(format!("{d:?}").bytes().map(u64::from));
                s
            }
            Op::Simplify => {
                let (mut nv, mut nt) = (0usize, 0usize);
                let mut pos = vec![0.0f64; 3 * m.nv];
                let mut ids = vec![0u32; m.nv];
                let mut tris = vec![0u32; 3 * m.nt];
                let s = spherize_simplify(
                    m.p.as_ptr(),
                    0,
                    m.nv,
                    m.t.as_ptr(),
                    m.nt,
                    &o,
                    m.nv,
                    m.nt,
                    &mut nv,
                    &mut nt,
                    pos.as_mut_ptr(),
                    ids.as_mut_ptr(),
                    tris.as_mut_ptr(),
                );
                fingerprint = vec![nv as u64, nt as u64];
                fingerprint.extend(bits(&pos[..3 * nv.min(m.nv)]));
                fingerprint.extend(ids[..nv.min(m.nv)].iter().map(|&x| x as u64));
                fingerprint.extend(tris[..3 * nt.min(m.nt)].iter().map(|&x| x as u64));
                s
            }
        }
    };
    let message = if status == Status::Ok {
        String::new()
    } else {
        last_error()
    };
    Outcome {
        status,
        fingerprint,
        progress_calls: counter.calls,
        message,
    }
}

fn meshes() -> Vec<MeshData> {
    let mut v = vec![
        flat("tetrahedron", &shapes::tetrahedron()),
        flat("cube", &shapes::cube()),
        flat("cube-inward", &shapes::inward(shapes::cube())),
        flat("twisted-starfish", &shapes::twisted_starfish(2)),
        flat("noisy-blob", &shapes::noisy_blob(2)),
        flat("irregular-ellipsoid", &shapes::irregular_ellipsoid(2)),
        flat("bent-dumbbell", &shapes::bent_dumbbell(2)),
    ];
    // and one invalid mesh: a tetrahedron with a face missing
    let mut open = flat("open-tetrahedron", &shapes::tetrahedron());
    open.t.truncate(9);
    open.nt = 3;
    v.push(open);
    v
}

/// The jobs, in a fixed order: every operation on every mesh, on 1, 2 or 3
/// optimizer threads, and cancelled map and simplify calls at several
/// progress calls (each below the number of calls the run makes alone).
fn jobs(meshes: &[MeshData], alone: &dyn Fn(Job) -> Outcome) -> Vec<Job> {
    let mut out = Vec::new();
    for mesh in 0..meshes.len() {
        for op in [Op::Map, Op::Validate, Op::Measure, Op::Simplify] {
            for threads in [1, 2, 3] {
                out.push(Job {
                    mesh,
                    op,
                    threads,
                    stop_at: 0,
                });
            }
            if matches!(op, Op::Map | Op::Simplify) {
                let full = alone(Job {
                    mesh,
                    op,
                    threads: 1,
                    stop_at: 0,
                });
                if full.status != Status::Ok {
                    continue;
                }
                let n = full.progress_calls;
                for stop_at in [1, n.div_ceil(2), n] {
                    if (1..=n).contains(&stop_at) {
                        out.push(Job {
                            mesh,
                            op,
                            threads: 2,
                            stop_at,
                        });
                    }
                }
            }
        }
    }
    out
}

fn stress(seconds: f64) {
    let meshes = meshes();
    // The sphere each mesh is measured against: its map, run alone.
    let spheres: Vec<Vec<f64>> = meshes
        .iter()
        .map(|m| {
            let o = run(
                Job {
                    mesh: 0,
                    op: Op::Map,
                    threads: 1,
                    stop_at: 0,
                },
                m,
                &[],
            );
            if o.status == Status::Ok {
                o.fingerprint[..3 * m.nv]
                    .iter()
                    .map(|&b| f64::from_bits(b))
                    .collect()
            } else {
                vec![0.0; 3 * m.nv]
            }
        })
        .collect();
    let alone = |j: Job| run(j, &meshes[j.mesh], &spheres[j.mesh]);
    let jobs = jobs(&meshes, &alone);
    // Every job alone, first: the reference.
    let reference: Vec<Outcome> = jobs.iter().map(|&j| alone(j)).collect();
    for (j, r) in jobs.iter().zip(&reference) {
        if j.stop_at != 0 {
            assert_eq!(r.status, Status::Cancelled, "{j:?} alone: {}", r.message);
        }
    }
    let cancelled_jobs = jobs.iter().filter(|j| j.stop_at != 0).count();
    println!(
        "{} jobs ({} cancelled) on {} meshes; running 16 threads for {seconds} s",
        jobs.len(),
        cancelled_jobs,
        meshes.len()
    );

    let next = AtomicUsize::new(0);
    let calls = AtomicUsize::new(0);
    let cancels = AtomicUsize::new(0);
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    std::thread::scope(|s| {
        for thread in 0..16 {
            let (jobs, reference, meshes, spheres) = (&jobs, &reference, &meshes, &spheres);
            let (next, calls, cancels) = (&next, &calls, &cancels);
            s.spawn(move || {
                // Threads start at different places of the sequence, so that
                // different calls overlap.
                let mut k = thread * 7;
                loop {
                    let i = (next.fetch_add(1, Ordering::Relaxed) + k) % jobs.len();
                    k += 1;
                    let j = jobs[i];
                    let got = run(j, &meshes[j.mesh], &spheres[j.mesh]);
                    let want = &reference[i];
                    assert_eq!(
                        got.status, want.status,
                        "{j:?} on {}: {}",
                        meshes[j.mesh].name, got.message
                    );
                    assert!(
                        got.fingerprint == want.fingerprint,
                        "{j:?} on {}: the result differs from the same call run alone",
                        meshes[j.mesh].name
                    );
                    assert_eq!(got.message, want.message, "{j:?}: the message differs");
                    if j.stop_at != 0 {
                        assert_eq!(got.status, Status::Cancelled);
                        assert!(got.message.contains("cancelled"), "{}", got.message);
                        cancels.fetch_add(1, Ordering::Relaxed);
                    }
                    calls.fetch_add(1, Ordering::Relaxed);
                    if Instant::now() >= deadline {
                        break;
                    }
                }
            });
        }
    });
    let n = calls.load(Ordering::Relaxed);
    println!(
        "{n} calls on 16 threads, {} of them cancelled: every result identical to the call alone",
        cancels.load(Ordering::Relaxed)
    );
    assert!(n >= 16, "each thread made at least one call");
}

#[test]
fn sixteen_threads_give_the_results_of_each_call_alone() {
    let seconds = std::env::var("SPHERIZE_STRESS_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    stress(seconds);
}
