//! Resource bounds, stated and tested: the memory and work of the main commands grow at most
//! near-linearly with the input.
//!
//! Each command runs on two inputs of known size ratio `r` and the test compares deterministic
//! measures, never times: the peak of live heap bytes, the total of bytes allocated (a stand-in for
//! work: each pass over the data allocates its outputs and scratch) and the size of the output (the
//! nonzeros of an operator, the vertices a command creates). "Near-linear" is `measure(large) /
//! measure(small) ≤ SLACK · r`, which admits an `n log n` term (sparse Cholesky's fill-in) and fixed
//! costs, and fails anything quadratic by a wide margin.
//!
//! Heap use is counted by the global allocator of this test binary, for the threads of the test
//! being measured only: each test takes one lock and runs in its own one-thread rayon pool whose
//! worker is the counted thread (so allocations come in the same order on every run and machine,
//! and the harness's threads are not counted). The allocator also refuses to let those threads hold more
//! than [`HEAP_CAP`] at once, so a command that blows up aborts this binary instead of exhausting
//! the machine.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicIsize, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use beltrami::fairing::{fill_holes, FairOptions};
use beltrami::flow::{evolve, FlowOptions, Stepping};
use beltrami::io::{self, Encoding, Format};
use beltrami::{assemble, curvature, shapes, Scheme, Topology, TriMesh};

// ---- a counting allocator ---------------------------------------------------------------------

/// More live heap than this at once is a blow-up: the allocation fails and the binary aborts with
/// "memory allocation of N bytes failed".
const HEAP_CAP: isize = 3 << 30;

struct Counting;

thread_local! {
    /// Whether this thread's allocations are counted: the measuring test's thread and its pool's
    /// workers, never the test harness's own threads or the tests waiting for the lock.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

/// Live bytes allocated by counted threads (signed: a counted thread may free what another
/// allocated).
static LIVE: AtomicIsize = AtomicIsize::new(0);
static PEAK: AtomicIsize = AtomicIsize::new(0);
static TOTAL: AtomicUsize = AtomicUsize::new(0);
static COUNT: AtomicUsize = AtomicUsize::new(0);

fn counted() -> bool {
    COUNTED.try_with(Cell::get).unwrap_or(false)
}

impl Counting {
    /// Books `size` more bytes; false when that would pass [`HEAP_CAP`].
    fn grow(size: usize) -> bool {
        if !counted() {
            return true;
        }
        let size = size as isize;
        let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
        if live > HEAP_CAP {
            LIVE.fetch_sub(size, Ordering::Relaxed);
            return false;
        }
        PEAK.fetch_max(live, Ordering::Relaxed);
        TOTAL.fetch_add(size as usize, Ordering::Relaxed);
        COUNT.fetch_add(1, Ordering::Relaxed);
        true
    }

    fn shrink(size: usize) {
        if counted() {
            LIVE.fetch_sub(size as isize, Ordering::Relaxed);
        }
    }
}

// SAFETY: every call is forwarded to `System` unchanged; the counters only observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !Self::grow(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if p.is_null() {
            Self::shrink(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !Self::grow(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if p.is_null() {
            Self::shrink(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        Self::shrink(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old && !Self::grow(new_size - old) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if p.is_null() {
            if new_size > old {
                Self::shrink(new_size - old);
            }
        } else if new_size < old {
            Self::shrink(old - new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What one measured call allocated.
#[derive(Debug, Clone, Copy)]
struct Usage {
    /// Peak live heap above what was live before the call.
    peak: usize,
    /// Bytes allocated in all.
    total: usize,
    /// Number of allocations (printed, not bounded: a sparse factorisation allocates per
    /// supernode, and there are more of them on larger meshes without more work each).
    count: usize,
}

static MEASURING: Mutex<()> = Mutex::new(());

/// Runs each test body alone (see the module docs) in a one-thread pool.
fn exclusive<T>(body: impl FnOnce() -> T + Send) -> T
where
    T: Send,
{
    let _alone = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let exited = Arc::new(AtomicUsize::new(0));
    let on_exit = Arc::clone(&exited);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .start_handler(|_| COUNTED.with(|c| c.set(true)))
        // A worker's thread-locals (the dense kernels' buffers) are freed after it exits, maybe
        // while the next test measures: they must not count there.
        .exit_handler(move |_| {
            COUNTED.with(|c| c.set(false));
            on_exit.fetch_add(1, Ordering::SeqCst);
        })
        .build()
        .expect("a thread pool");
    let out = pool.install(body);
    drop(pool);
    while exited.load(Ordering::SeqCst) < THREADS {
        std::thread::yield_now();
    }
    out
}

/// Workers of each test's pool: one, so the order of allocations, and with it the peak, is the same
/// on every run.
const THREADS: usize = 1;

/// Measures the heap use of `f` (call it inside [`exclusive`]). `f` runs once unmeasured first:
/// the dense kernels under the sparse factorisations keep scratch buffers for the process's
/// lifetime, allocated on first use, and those are not the cost of any one call.
fn measure<T>(f: impl Fn() -> T) -> (T, Usage) {
    drop(f());
    let live = LIVE.load(Ordering::SeqCst);
    PEAK.store(live, Ordering::SeqCst);
    let (total, count) = (TOTAL.load(Ordering::SeqCst), COUNT.load(Ordering::SeqCst));
    let out = f();
    let usage = Usage {
        peak: (PEAK.load(Ordering::SeqCst) - live).max(0) as usize,
        total: TOTAL.load(Ordering::SeqCst) - total,
        count: COUNT.load(Ordering::SeqCst) - count,
    };
    (out, usage)
}

/// `measure(large)/measure(small)` may exceed the size ratio by this much (an `n log n` term and
/// fixed costs); a quadratic cost exceeds it by the size ratio itself.
const SLACK: f64 = 1.5;

/// Checks that `large` grew at most near-linearly over `small` for inputs `ratio` times larger,
/// and prints the measured ratios.
fn assert_near_linear(what: &str, ratio: f64, small: Usage, large: Usage) {
    let bound = SLACK * ratio;
    let peak = large.peak as f64 / small.peak.max(1) as f64;
    let total = large.total as f64 / small.total.max(1) as f64;
    let count = large.count as f64 / small.count.max(1) as f64;
    println!(
        "{what}: input ×{ratio:.2}: peak ×{peak:.2} ({} → {} B), allocated ×{total:.2} ({} → {} B), \
         allocations ×{count:.2}",
        small.peak, large.peak, small.total, large.total
    );
    assert!(
        peak <= bound,
        "{what}: peak heap grew ×{peak:.2} for input ×{ratio:.2} (bound ×{bound:.2})"
    );
    assert!(
        total <= bound,
        "{what}: bytes allocated grew ×{total:.2} for input ×{ratio:.2} (bound ×{bound:.2})"
    );
}

/// Checks an output size (nonzeros, vertices) the same way.
fn assert_output_near_linear(what: &str, ratio: f64, small: usize, large: usize) {
    let grew = large as f64 / small.max(1) as f64;
    println!("{what}: input ×{ratio:.2}: output ×{grew:.2} ({small} → {large})");
    assert!(
        grew <= SLACK * ratio,
        "{what}: output grew ×{grew:.2} for input ×{ratio:.2}"
    );
}

// ---- inputs -----------------------------------------------------------------------------------

/// The two sizes of the regular inputs: a jittered torus of about 2,300 and 9,200 vertices, whose
/// valences stay near 6 so every scheme's support is bounded.
fn tori() -> (TriMesh, TriMesh) {
    (
        shapes::jittered_torus(2.0, 0.7, 64, 36, 0.2, 7),
        shapes::jittered_torus(2.0, 0.7, 128, 72, 0.2, 7),
    )
}

fn size_ratio(small: &TriMesh, large: &TriMesh) -> f64 {
    large.vertex_count() as f64 / small.vertex_count() as f64
}

// ---- readers ----------------------------------------------------------------------------------

#[test]
fn readers_are_linear_in_the_file() {
    exclusive(|| {
        let (small, large) = tori();
        for (format, encoding) in [
            (Format::Obj, Encoding::Ascii),
            (Format::Off, Encoding::Ascii),
            (Format::Ply, Encoding::Ascii),
            (Format::Ply, Encoding::BinaryLittleEndian),
            (Format::Stl, Encoding::Ascii),
            (Format::Stl, Encoding::BinaryLittleEndian),
        ] {
            let bytes = |mesh: &TriMesh| {
                let mut out = Vec::new();
                match format {
                    Format::Obj => io::write_obj(&mut out, mesh),
                    Format::Off => io::write_off(&mut out, mesh),
                    Format::Ply => io::write_ply(&mut out, mesh, &[], None, encoding),
                    Format::Stl => io::write_stl(&mut out, mesh, encoding),
                }
                .expect("writing to memory");
                out
            };
            let (a, b) = (bytes(&small), bytes(&large));
            let ratio = b.len() as f64 / a.len() as f64;
            let (ma, ua) = measure(|| io::read_from(&a[..], format).expect("reads"));
            let (mb, ub) = measure(|| io::read_from(&b[..], format).expect("reads"));
            assert_eq!(ma.face_count(), small.face_count());
            assert_eq!(mb.face_count(), large.face_count());
            assert_near_linear(
                &format!("read {} {encoding:?}", format.name()),
                ratio,
                ua,
                ub,
            );
        }
    });
}

// ---- topology, assembly, curvature -------------------------------------------------------------

#[test]
fn topology_is_linear() {
    exclusive(|| {
        let (small, large) = tori();
        let (_, a) = measure(|| Topology::new(&small).expect("manifold"));
        let (_, b) = measure(|| Topology::new(&large).expect("manifold"));
        assert_near_linear("topology", size_ratio(&small, &large), a, b);
    });
}

/// Topology and one assembly of `scheme` on each mesh: (usage, nnz) for both.
fn assembly_usage(scheme: Scheme, small: &TriMesh, large: &TriMesh) -> [(Usage, usize); 2] {
    [small, large].map(|mesh| {
        let (op, usage) = measure(|| {
            let topology = Topology::new(mesh).expect("manifold");
            assemble(mesh, &topology, scheme).expect("assembles")
        });
        (usage, op.matrix().nnz())
    })
}

#[test]
fn every_scheme_assembles_in_linear_memory_and_output() {
    exclusive(|| {
        let (small, large) = tori();
        let ratio = size_ratio(&small, &large);
        for scheme in Scheme::ALL {
            let [(a, nnz_a), (b, nnz_b)] = assembly_usage(scheme, &small, &large);
            assert_near_linear(&format!("topology + {scheme}"), ratio, a, b);
            assert_output_near_linear(&format!("{scheme} nonzeros"), ratio, nnz_a, nnz_b);
        }
    });
}

#[test]
fn curvature_is_linear() {
    exclusive(|| {
        let (small, large) = tori();
        let usage = [&small, &large].map(|mesh| {
            let topology = Topology::new(mesh).expect("manifold");
            let op = assemble(mesh, &topology, Scheme::Meyer).expect("assembles");
            measure(|| {
                let h = curvature::mean_curvature(mesh, &topology, &op).expect("lengths agree");
                let (k, _) = curvature::gaussian_curvature(mesh, &topology).unwrap();
                (h, k)
            })
            .1
        });
        assert_near_linear("curvature", size_ratio(&small, &large), usage[0], usage[1]);
    });
}

// ---- one smoothing step ------------------------------------------------------------------------

#[test]
fn one_smoothing_step_is_near_linear() {
    exclusive(|| {
        let (small, large) = tori();
        let ratio = size_ratio(&small, &large);
        for stepping in [Stepping::SemiImplicit, Stepping::Explicit] {
            let usage = [&small, &large].map(|mesh| {
                let topology = Topology::new(mesh).expect("manifold");
                let mut options = FlowOptions::default();
                options.steps = 1;
                options.stepping = stepping;
                options.dt = 1e-5;
                measure(|| {
                    let mut mesh = mesh.clone();
                    evolve(&mut mesh, &topology, &options, None, &mut |_, _| true)
                        .expect("one small step")
                })
                .1
            });
            assert_near_linear(
                &format!("smooth, one {stepping:?} step"),
                ratio,
                usage[0],
                usage[1],
            );
        }
    });
}

// ---- hole filling ------------------------------------------------------------------------------

/// An open fan: one centre vertex and a boundary loop of `m` vertices, so the hole has `m` (the
/// issue's `fan10k.off` for `m` = 10,000).
fn open_fan(m: usize) -> TriMesh {
    shapes::fan(m, 0.5)
}

/// A `4m × 4m` grid with an `m × m` square hole in the middle: two loops (the hole, `4m` vertices,
/// and the outer boundary, `16m`), both filled.
fn holed_grid(m: usize) -> TriMesh {
    let (positions, faces) = shapes::grid(4 * m, 4 * m).into_parts();
    let (lo, hi) = ((3 * m / 2) as f64, (5 * m / 2) as f64);
    let inside = |f: &[u32; 3]| {
        let c = f.map(|v| positions[v as usize]);
        let (x, y) = (
            (c[0][0] + c[1][0] + c[2][0]) / 3.0,
            (c[0][1] + c[1][1] + c[2][1]) / 3.0,
        );
        x > lo && x < hi && y > lo && y < hi
    };
    let faces = faces.into_iter().filter(|f| !inside(f)).collect();
    TriMesh::new(positions, faces).expect("a valid mesh")
}

/// Fills the holes of both meshes and compares the cost with the size of the work, the input plus
/// the vertices created: linear in the patch it makes, whatever size of patch that is. Returns the
/// large one's usage.
fn assert_hole_filling_near_linear(small: &TriMesh, large: &TriMesh) -> Usage {
    let mut options = FairOptions::default();
    options.steps = 2;
    let [(a, out_a), (b, out_b)] = [small, large].map(|mesh| {
        let (filled, usage) = measure(|| fill_holes(mesh, &options));
        let size = mesh.vertex_count()
            + filled
                .as_ref()
                .map_or(0, |f| f.vertex_count() - mesh.vertex_count());
        println!(
            "fill holes: {} vertices → {}",
            mesh.vertex_count(),
            filled
                .as_ref()
                .map_or_else(|e| e.to_string(), |f| f.vertex_count().to_string())
        );
        (usage, size)
    });
    let ratio = out_b as f64 / out_a as f64;
    assert_near_linear("fill holes (input and patch vertices)", ratio, a, b);
    b
}

#[test]
fn hole_filling_is_linear_in_the_patch_on_small_holes() {
    exclusive(|| {
        assert_hole_filling_near_linear(&holed_grid(12), &holed_grid(24));
    });
}

#[test]
fn a_hole_of_10000_vertices_is_filled_or_refused_in_bounded_memory() {
    exclusive(|| {
        let usage = assert_hole_filling_near_linear(&open_fan(1_000), &open_fan(10_000));
        assert!(
            usage.peak < 1 << 30,
            "filling a 10,000-vertex hole held {} MiB at once",
            usage.peak >> 20
        );
    });
}

// ---- a vertex of valence 10,000 ----------------------------------------------------------------

/// The bicone of the issue: `valence` vertices on the equator and two apexes of that valence.
fn bicone(valence: usize) -> TriMesh {
    shapes::bipyramid(valence)
}

/// Two-ring schemes: every equator vertex's two-ring holds the whole equator.
const TWO_RING: [Scheme; 4] = [
    Scheme::AveragedGradient,
    Scheme::LoopGradient,
    Scheme::Fitting2Ring,
    Scheme::Auto,
];

fn assert_high_valence_near_linear(schemes: &[Scheme]) {
    let (small, large) = (bicone(1_000), bicone(10_000));
    let ratio = size_ratio(&small, &large);
    for &scheme in schemes {
        let [(a, nnz_a), (b, nnz_b)] = assembly_usage(scheme, &small, &large);
        assert_near_linear(&format!("valence 1,000 → 10,000: {scheme}"), ratio, a, b);
        assert_output_near_linear(
            &format!("valence 10,000: {scheme} nonzeros"),
            ratio,
            nnz_a,
            nnz_b,
        );
        // Curvature too: it is what `beltrami curvature` runs after assembly.
        let usage = [&small, &large].map(|mesh| {
            let topology = Topology::new(mesh).expect("manifold");
            let op = assemble(mesh, &topology, scheme).expect("assembles");
            measure(|| curvature::mean_curvature(mesh, &topology, &op).expect("lengths agree")).1
        });
        assert_near_linear(
            &format!("valence 10,000: {scheme} curvature"),
            ratio,
            usage[0],
            usage[1],
        );
    }
}

#[test]
fn one_ring_schemes_are_linear_at_a_vertex_of_valence_10000() {
    exclusive(|| {
        let one_ring: Vec<Scheme> = Scheme::ALL
            .into_iter()
            .filter(|s| !TWO_RING.contains(s))
            .collect();
        assert_high_valence_near_linear(&one_ring);
    });
}

#[test]
fn two_ring_schemes_are_near_linear_at_a_vertex_of_valence_10000() {
    exclusive(|| assert_high_valence_near_linear(&TWO_RING));
}
