//! Assembly times of Xu's operators on `shapes::benchmark_mesh`: Δ⁴ (`meyer`), the gradients ∇ᴬ and
//! ∇ᴸ, the indirect Δᴬ and Δᴸ (which include their gradient's assembly), the direct Δᴰ and the
//! fitting Δᶠ; best of `--repeat` rounds (each round calls every operator once, so all see the same
//! machine load), with each time's ratio to Δ⁴'s. "via ∇ matrix" times the
//! general composition `indirect::divergence_of` on an assembled gradient, for comparison with the
//! fused assembly `assemble` uses. Δᴬ and Δᴸ are timed both ways a caller can assemble them: the
//! plain rows by `assemble`, which merges and sorts every row, and "with pattern" by
//! `assemble_with_pattern` on a `TwoRingPattern` built once beforehand (untimed; as a flow does);
//! "two-ring pattern" times building that pattern. "1st call" rows time an assembly on a topology
//! built afresh (untimed) for each round and are also compared with Δ⁴'s first call: every
//! operator's first call reads a topology just written, and Δᴰ's also builds the vertices across
//! the ring edges, which the topology keeps.
//!
//! ```text
//! cargo run --release --example bench_xu -- [--faces N] [--repeat K] [--consecutive]
//! ```

use std::time::Instant;

use beltrami::operator::{assemble_with_pattern, gradient, indirect, TwoRingPattern};
use beltrami::{assemble, shapes, Scheme, Topology};

/// Seconds one call of `f` takes.
fn time<T>(f: &mut impl FnMut() -> T) -> f64 {
    let t0 = Instant::now();
    std::hint::black_box(f());
    t0.elapsed().as_secs_f64()
}

/// `f` as a job that times itself.
fn timed<'a>(mut f: impl FnMut() + 'a) -> Box<dyn FnMut() -> f64 + 'a> {
    Box::new(move || time(&mut f))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut faces = 1_000_000usize;
    let mut repeat = 3usize;
    let mut consecutive = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--faces" => faces = args.next().ok_or("--faces needs a value")?.parse()?,
            "--repeat" => repeat = args.next().ok_or("--repeat needs a value")?.parse()?,
            "--consecutive" => consecutive = true,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let repeat = repeat.max(1);
    let mesh = shapes::benchmark_mesh(faces);
    let topology = Topology::new(&mesh)?;
    let pattern = TwoRingPattern::new(&topology);
    let (mesh, topology, pattern) = (&mesh, &topology, &pattern);
    let scheme = |s: Scheme| move || drop(assemble(mesh, topology, s).expect("assembles"));
    let with_pattern = |s: Scheme| {
        move || drop(assemble_with_pattern(mesh, topology, s, pattern).expect("assembles"))
    };
    // The first assembly on a topology built afresh, timed alone.
    let first_call = |s: Scheme| {
        move || {
            let fresh = Topology::new(mesh).expect("builds");
            time(&mut || drop(assemble(mesh, &fresh, s).expect("assembles")))
        }
    };
    type Job<'a> = (&'static str, Box<dyn FnMut() -> f64 + 'a>);
    let mut jobs: Vec<Job> = vec![
        ("Δ⁴", timed(scheme(Scheme::Meyer))),
        (
            "∇ᴬ",
            timed(|| drop(gradient::averaged_gradient(mesh, topology).expect("assembles"))),
        ),
        (
            "∇ᴸ",
            timed(|| drop(gradient::loop_gradient(mesh, topology).expect("assembles"))),
        ),
        ("Δᴬ", timed(scheme(Scheme::AveragedGradient))),
        ("Δᴸ", timed(scheme(Scheme::LoopGradient))),
        (
            "Δᴬ with pattern",
            timed(with_pattern(Scheme::AveragedGradient)),
        ),
        ("Δᴸ with pattern", timed(with_pattern(Scheme::LoopGradient))),
        (
            "two-ring pattern",
            timed(|| drop(TwoRingPattern::new(topology))),
        ),
        ("Δ⁴, 1st call", Box::new(first_call(Scheme::Meyer))),
        ("Δᴰ, 1st call", Box::new(first_call(Scheme::Direct))),
        (
            "Δᴬ, 1st call",
            Box::new(first_call(Scheme::AveragedGradient)),
        ),
        ("Δᴸ, 1st call", Box::new(first_call(Scheme::LoopGradient))),
        (
            "Δᴬ via ∇ᴬ matrix",
            timed(|| {
                let g = gradient::averaged_gradient(mesh, topology).expect("assembles");
                drop(
                    indirect::divergence_of(mesh, topology, &g, Scheme::AveragedGradient)
                        .expect("assembles"),
                );
            }),
        ),
        (
            "Δᴸ via ∇ᴸ matrix",
            timed(|| {
                let g = gradient::loop_gradient(mesh, topology).expect("assembles");
                drop(
                    indirect::divergence_of(mesh, topology, &g, Scheme::LoopGradient)
                        .expect("assembles"),
                );
            }),
        ),
        ("Δᴰ", timed(scheme(Scheme::Direct))),
        ("Δᶠ", timed(scheme(Scheme::Fitting))),
    ];
    // Rounds of one call each, so that every operator's best time comes from the same stretches of
    // machine load (times on a shared machine drift by up to 2× within minutes).
    let mut rows: Vec<(&str, f64)> = jobs
        .iter()
        .map(|(name, _)| (*name, f64::INFINITY))
        .collect();
    // With `--consecutive`, each operator's calls run back to back instead: then the allocator hands
    // each call the memory the previous one freed, and arrays below its mapping threshold (Δ⁴'s, not
    // the larger ones) skip the first-touch page faults a single assembly pays.
    if consecutive {
        for ((_, job), (_, t)) in jobs.iter_mut().zip(&mut rows) {
            for _ in 0..repeat {
                *t = t.min(job());
            }
        }
    } else {
        for _ in 0..repeat {
            for ((_, job), (_, t)) in jobs.iter_mut().zip(&mut rows) {
                *t = t.min(job());
            }
        }
    }
    println!(
        "{} faces, {} vertices, {} threads, best of {repeat} {}",
        mesh.face_count(),
        mesh.vertex_count(),
        rayon::current_num_threads(),
        if consecutive {
            "consecutive calls"
        } else {
            "rounds"
        }
    );
    println!(
        "topology {:.1} MB, {:.1} MB with the vertices across the ring edges; two-ring pattern {:.1} MB",
        Topology::new(mesh)?.heap_bytes() as f64 / 1e6,
        topology.heap_bytes() as f64 / 1e6,
        pattern.heap_bytes() as f64 / 1e6
    );
    let base = rows[0].1;
    let first = rows
        .iter()
        .find(|(name, _)| *name == "Δ⁴, 1st call")
        .map_or(base, |r| r.1);
    for (name, t) in &rows {
        print!("{name:22} {t:8.4} s  {:5.2}× Δ⁴", t / base);
        if name.ends_with("1st call") {
            print!("  {:5.2}× Δ⁴'s 1st call", t / first);
        }
        println!();
    }
    Ok(())
}
