//! Criterion benchmarks on `shapes::benchmark_mesh(1_000_000)` (~1M faces): topology construction,
//! assembly of every scheme (`Scheme::ALL`; schemes that report `Unsupported` are skipped), and
//! applying an assembled operator to the positions. Δᴬ and Δᴸ assemble on a two-ring pattern built
//! beforehand (`assemble_with_pattern`, as a flow does), and Δᴰ on the vertices across the ring
//! edges (kept by the topology after the warm-up call); `assemble-first-call` times them and Δ⁴ on a
//! fresh topology each iteration, where Δᴬ and Δᴸ merge their rows (no pattern) and Δᴰ finds the
//! vertices across. Sample counts are kept small so `cargo bench`
//! finishes in a few minutes; the side-by-side comparison with libigl is `scripts/bench-vs-libigl`.

use beltrami::operator::{assemble_with_pattern, TwoRingPattern};
use beltrami::{assemble, shapes, Error, Scheme, Topology};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn operators(c: &mut Criterion) {
    let mesh = shapes::benchmark_mesh(1_000_000);
    let topology = Topology::new(&mesh).expect("the benchmark mesh is manifold");
    let pattern = TwoRingPattern::new(&topology);

    let mut group = c.benchmark_group("topology");
    group.sample_size(10);
    group.throughput(Throughput::Elements(mesh.face_count() as u64));
    group.bench_function("new", |b| b.iter(|| Topology::new(&mesh).unwrap()));
    group.finish();

    let mut group = c.benchmark_group("assemble");
    group.sample_size(10);
    group.throughput(Throughput::Elements(mesh.vertex_count() as u64));
    let mut schemes = Scheme::ALL.to_vec();
    schemes.push(Scheme::UmbrellaEdge { alpha: 2.0 });
    for scheme in schemes {
        match assemble(&mesh, &topology, scheme) {
            Err(Error::Unsupported(_)) => continue,
            Err(e) => panic!("{scheme}: {e}"),
            Ok(_) => {}
        }
        let name = match scheme {
            Scheme::UmbrellaEdge { alpha } => format!("umbrella-edge({alpha})"),
            s => s.name().to_string(),
        };
        group.bench_function(name, |b| {
            b.iter(|| assemble_with_pattern(&mesh, &topology, scheme, &pattern).unwrap())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("assemble-first-call");
    group.sample_size(10);
    group.throughput(Throughput::Elements(mesh.vertex_count() as u64));
    for scheme in [
        Scheme::Meyer,
        Scheme::Direct,
        Scheme::AveragedGradient,
        Scheme::LoopGradient,
    ] {
        group.bench_function(scheme.name(), |b| {
            b.iter_batched(
                || Topology::new(&mesh).unwrap(),
                |fresh| assemble(&mesh, &fresh, scheme).unwrap(),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();

    let op = assemble(&mesh, &topology, Scheme::Meyer).unwrap();
    let m = op.matrix();
    let bytes =
        std::mem::size_of_val(m.row_offsets()) + m.nnz() * 12 + 2 * mesh.vertex_count() * 24;
    let mut out = vec![[0.0; 3]; mesh.vertex_count()];
    let mut f_out = vec![0.0; mesh.vertex_count()];
    let f: Vec<f64> = mesh.positions().iter().map(|p| p[0]).collect();
    let mut group = c.benchmark_group("apply");
    group.sample_size(20);
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function("meyer_vec3", |b| {
        b.iter(|| op.apply_vec3_into(mesh.positions(), &mut out).unwrap())
    });
    group.bench_function("meyer_scalar", |b| {
        b.iter(|| op.apply_into(&f, &mut f_out).unwrap())
    });
    group.finish();
}

criterion_group!(benches, operators);
criterion_main!(benches);
