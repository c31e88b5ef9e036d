//! Flow benchmarks on a ~1M-face mesh (`shapes::benchmark_mesh`; `BELTRAMI_BENCH_FACES` overrides):
//! one explicit step (the fused update on an assembled operator, next to one plain sparse mat-vec
//! over the positions, and a whole `evolve` step with its assembly), and one semi-implicit
//! step (assembly + factorisation + solve).
//!
//! `cargo bench --bench flow -- --compare DIR` instead writes the mesh to `DIR` (raw
//! `positions.f64`, `faces.u32`) and prints one JSON line of timings (minimum of a few runs), the
//! Rust half of `scripts/bench-flow-vs-libigl`.

use std::time::Instant;

use beltrami::flow::{evolve, explicit_mcf_step_into, Flow, FlowOptions, Stepping};
use beltrami::{assemble, shapes, Scheme, Topology, TriMesh};
use criterion::{black_box, Criterion};

fn faces() -> usize {
    std::env::var("BELTRAMI_BENCH_FACES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000)
}

fn options(stepping: Stepping, dt: f64) -> FlowOptions {
    let mut o = FlowOptions::default();
    o.flow = Flow::MeanCurvature;
    o.scheme = Scheme::Meyer;
    o.stepping = stepping;
    o.dt = dt;
    o.steps = 1;
    o
}

fn bench(c: &mut Criterion) {
    let mesh = shapes::benchmark_mesh(faces());
    let topology = Topology::new(&mesh).unwrap();
    let op = assemble(&mesh, &topology, Scheme::Meyer).unwrap();
    let pos = mesh.positions().to_vec();
    let mut out = vec![[0.0; 3]; pos.len()];
    let bound = explicit_mcf_step_into(&op, &pos, 0.0, &mut out).unwrap();
    let name = format!("{}k faces", mesh.face_count() / 1000);
    let mut g = c.benchmark_group(format!("flow/{name}"));
    g.sample_size(10);
    g.bench_function("sparse mat-vec over positions", |b| {
        b.iter(|| op.apply_vec3_into(black_box(&pos), &mut out).unwrap())
    });
    g.bench_function("explicit step on assembled operator", |b| {
        b.iter(|| explicit_mcf_step_into(&op, black_box(&pos), 0.5 * bound, &mut out).unwrap())
    });
    g.bench_function("assemble meyer", |b| {
        b.iter(|| assemble(black_box(&mesh), &topology, Scheme::Meyer).unwrap())
    });
    g.bench_function("evolve: one explicit step", |b| {
        b.iter_batched(
            || mesh.clone(),
            |mut m| {
                evolve(
                    &mut m,
                    &topology,
                    &options(Stepping::Explicit, 0.5 * bound),
                    None,
                    &mut |_, _| true,
                )
                .unwrap()
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.bench_function("evolve: one semi-implicit step", |b| {
        b.iter_batched(
            || mesh.clone(),
            |mut m| {
                evolve(
                    &mut m,
                    &topology,
                    &options(Stepping::SemiImplicit, 1e-3),
                    None,
                    &mut |_, _| true,
                )
                .unwrap()
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn best<T>(repeat: usize, mut f: impl FnMut() -> T) -> f64 {
    (0..repeat)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn write_raw(dir: &std::path::Path, mesh: &TriMesh) {
    std::fs::create_dir_all(dir).unwrap();
    let p: Vec<u8> = mesh
        .positions()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let f: Vec<u8> = mesh
        .faces()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(dir.join("positions.f64"), p).unwrap();
    std::fs::write(dir.join("faces.u32"), f).unwrap();
}

/// The Rust half of the libigl comparison: one implicit fairing step (Meyer's Δ⁴, i.e. libigl's
/// M⁻¹·cotmatrix, with `(M − dt·C) x⁺ = M x`), and the explicit step against a mat-vec.
fn compare(dir: &std::path::Path, dt: f64) {
    let mesh = shapes::benchmark_mesh(faces());
    write_raw(dir, &mesh);
    let topology = Topology::new(&mesh).unwrap();
    let t_topology = best(1, || Topology::new(&mesh).unwrap());
    let t_assemble = best(3, || assemble(&mesh, &topology, Scheme::Meyer).unwrap());
    let t_implicit = best(3, || {
        let mut m = mesh.clone();
        evolve(
            &mut m,
            &topology,
            &options(Stepping::SemiImplicit, dt),
            None,
            &mut |_, _| true,
        )
        .unwrap()
    });
    let op = assemble(&mesh, &topology, Scheme::Meyer).unwrap();
    let pos = mesh.positions().to_vec();
    let mut out = vec![[0.0; 3]; pos.len()];
    let t_matvec = best(20, || op.apply_vec3_into(&pos, &mut out).unwrap());
    let t_explicit = best(20, || {
        explicit_mcf_step_into(&op, &pos, 1e-9, &mut out).unwrap()
    });
    let mut m = mesh.clone();
    let mut o = options(Stepping::SemiImplicit, dt);
    o.steps = 1;
    let r = evolve(&mut m, &topology, &o, None, &mut |_, _| true).unwrap();
    println!(
        "{{\"faces\": {}, \"vertices\": {}, \"topology_s\": {t_topology}, \"assemble_s\": {t_assemble}, \
         \"implicit_step_s\": {t_implicit}, \"matvec_s\": {t_matvec}, \"explicit_step_s\": {t_explicit}, \
         \"factorization\": \"{}\"}}",
        mesh.face_count(),
        mesh.vertex_count(),
        r.factorization.map_or("none", |f| f.name())
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args.iter().position(|a| a == "--compare") {
        let dir = args.get(k + 1).expect("--compare DIR");
        let dt = args
            .iter()
            .position(|a| a == "--dt")
            .and_then(|k| args.get(k + 1))
            .and_then(|s| s.parse().ok())
            .unwrap_or(1e-3);
        compare(std::path::Path::new(dir), dt);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
