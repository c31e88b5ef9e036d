//! Assembly times of Xu's operators on `shapes::benchmark_mesh`: Δ⁴ (`meyer`), the gradients ∇ᴬ and
//! ∇ᴸ, the indirect Δᴬ and Δᴸ (which include their gradient's assembly), the direct Δᴰ and the
//! fitting Δᶠ; best of `--repeat` runs, with each time's ratio to Δ⁴'s. "via ∇ matrix" times the
//! general composition `indirect::divergence_of` on an assembled gradient, for comparison with the
//! fused assembly `assemble` uses.
//!
//! ```text
//! cargo run --release --example bench_xu -- [--faces N] [--repeat K]
//! ```

use std::time::Instant;

use beltrami::operator::{gradient, indirect};
use beltrami::{assemble, shapes, Scheme, Topology};

fn best<T>(repeat: usize, mut f: impl FnMut() -> T) -> f64 {
    (0..repeat)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(f());
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut faces = 1_000_000usize;
    let mut repeat = 3usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--faces" => faces = args.next().ok_or("--faces needs a value")?.parse()?,
            "--repeat" => repeat = args.next().ok_or("--repeat needs a value")?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let repeat = repeat.max(1);
    let mesh = shapes::benchmark_mesh(faces);
    let topology = Topology::new(&mesh)?;
    let (mesh, topology) = (&mesh, &topology);
    let scheme = |s: Scheme| move || assemble(mesh, topology, s).expect("assembles");
    let rows: Vec<(&str, f64)> = vec![
        ("Δ⁴", best(repeat, scheme(Scheme::Meyer))),
        (
            "∇ᴬ",
            best(repeat, || {
                gradient::averaged_gradient(mesh, topology).expect("assembles")
            }),
        ),
        (
            "∇ᴸ",
            best(repeat, || {
                gradient::loop_gradient(mesh, topology).expect("assembles")
            }),
        ),
        ("Δᴬ", best(repeat, scheme(Scheme::AveragedGradient))),
        ("Δᴸ", best(repeat, scheme(Scheme::LoopGradient))),
        (
            "Δᴬ via ∇ᴬ matrix",
            best(repeat, || {
                let g = gradient::averaged_gradient(mesh, topology).expect("assembles");
                indirect::divergence_of(mesh, topology, &g, Scheme::AveragedGradient)
                    .expect("assembles")
            }),
        ),
        (
            "Δᴸ via ∇ᴸ matrix",
            best(repeat, || {
                let g = gradient::loop_gradient(mesh, topology).expect("assembles");
                indirect::divergence_of(mesh, topology, &g, Scheme::LoopGradient)
                    .expect("assembles")
            }),
        ),
        ("Δᴰ", best(repeat, scheme(Scheme::Direct))),
        ("Δᶠ", best(repeat, scheme(Scheme::Fitting))),
    ];
    println!(
        "{} faces, {} vertices, {} threads, best of {repeat}",
        mesh.face_count(),
        mesh.vertex_count(),
        rayon::current_num_threads()
    );
    let base = rows[0].1;
    for (name, t) in &rows {
        println!("{name:18} {t:8.4} s  {:5.2}× Δ⁴", t / base);
    }
    Ok(())
}
