//! Assembly times of Xu's operators on `shapes::benchmark_mesh`: Δ⁴ (`meyer`), the gradients ∇ᴬ and
//! ∇ᴸ, the indirect Δᴬ and Δᴸ (which include their gradient's assembly), the direct Δᴰ and the
//! fitting Δᶠ; best of `--repeat` rounds (each round calls every operator once, so all see the same
//! machine load), with each time's ratio to Δ⁴'s. "via ∇ matrix" times the
//! general composition `indirect::divergence_of` on an assembled gradient, for comparison with the
//! fused assembly `assemble` uses. Δᴬ and Δᴸ merge their rows at their first call on a topology,
//! build its two-ring pattern at the second and reuse it from then on: the plain rows time calls on
//! one topology (the pattern built), "1st call" and "2nd call" that call on a topology built
//! afresh (untimed) for each round. First calls are also compared with Δ⁴'s first call on a fresh
//! topology: every operator's first call reads a topology just written, and Δᴰ's also builds the
//! vertices across the ring edges, which the topology keeps.
//!
//! ```text
//! cargo run --release --example bench_xu -- [--faces N] [--repeat K] [--consecutive]
//! ```

use std::time::Instant;

use beltrami::operator::{gradient, indirect};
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
    let (mesh, topology) = (&mesh, &topology);
    let scheme = |s: Scheme| move || drop(assemble(mesh, topology, s).expect("assembles"));
    // The `calls`-th assembly on a topology built afresh, timed alone.
    let nth_call = |s: Scheme, calls: usize| {
        move || {
            let fresh = Topology::new(mesh).expect("builds");
            for _ in 1..calls {
                drop(assemble(mesh, &fresh, s).expect("assembles"));
            }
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
        ("Δ⁴, 1st call", Box::new(nth_call(Scheme::Meyer, 1))),
        ("Δᴰ, 1st call", Box::new(nth_call(Scheme::Direct, 1))),
        (
            "Δᴬ, 1st call",
            Box::new(nth_call(Scheme::AveragedGradient, 1)),
        ),
        (
            "Δᴬ, 2nd call",
            Box::new(nth_call(Scheme::AveragedGradient, 2)),
        ),
        ("Δᴸ, 1st call", Box::new(nth_call(Scheme::LoopGradient, 1))),
        ("Δᴸ, 2nd call", Box::new(nth_call(Scheme::LoopGradient, 2))),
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
        "topology {:.1} MB, {:.1} MB with the two-ring pattern",
        Topology::new(mesh)?.heap_bytes() as f64 / 1e6,
        topology.heap_bytes() as f64 / 1e6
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
