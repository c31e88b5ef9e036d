//! The Meyer pair `(C, M)` against the Δ⁴ assembly on a jittered torus of about 1M faces, in
//! alternating runs (Δ⁴; the operator with its pair over the one-rings; `(C, M)` alone over the
//! one-rings; the pair from the face list), printing each
//! one's median and the ratios:
//!
//! ```text
//! cargo run --release --example bench_pair -- [--faces N] [--rounds K]
//! ```

use std::time::Instant;

use beltrami::operator::cotan_pair::{cotan_pair_on, cotan_stiffness, mass_matrix};
use beltrami::operator::{assemble_with_pair, MassKind};
use beltrami::{assemble, shapes, Scheme, Topology};

fn time<T>(f: impl FnOnce() -> T) -> f64 {
    let t0 = Instant::now();
    std::hint::black_box(f());
    t0.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut faces, mut rounds) = (1_000_000usize, 7usize);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--faces" => faces = args.next().ok_or("--faces needs a value")?.parse()?,
            "--rounds" => rounds = args.next().ok_or("--rounds needs a value")?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let nv = ((faces as f64 / 4.0).sqrt().round() as usize).max(3);
    let mesh = shapes::jittered_torus(1.0, 0.4, 2 * nv, nv, 0.3, 7);
    let (mut topo, mut delta, mut pair, mut from_faces) = (vec![], vec![], vec![], vec![]);
    let mut c_and_m = vec![];
    for _ in 0..rounds.max(1) {
        topo.push(time(|| Topology::new(&mesh).unwrap()));
        let topology = Topology::new(&mesh)?;
        delta.push(time(|| assemble(&mesh, &topology, Scheme::Meyer).unwrap()));
        pair.push(time(|| {
            assemble_with_pair(&mesh, &topology, Scheme::Meyer, None).unwrap()
        }));
        c_and_m.push(time(|| {
            cotan_pair_on(&mesh, &topology, Scheme::Meyer, None).unwrap()
        }));
        from_faces.push(time(|| {
            (
                cotan_stiffness(&mesh).unwrap(),
                mass_matrix(&mesh, MassKind::Mixed),
            )
        }));
    }
    let (t, d, p, f) = (
        median(topo),
        median(delta),
        median(pair),
        median(from_faces),
    );
    let cm = median(c_and_m);
    println!("(C, M) alone over one-rings {cm:.4} s: / Δ⁴ {:.2}", cm / d);
    println!(
        "faces {} vertices {}",
        mesh.face_count(),
        mesh.vertex_count()
    );
    println!("topology {t:.4} s, Δ⁴ {d:.4} s, pair (C, M, Δ⁴) over one-rings {p:.4} s, pair from the face list {f:.4} s");
    println!("pair / Δ⁴: {:.2}", p / d);
    println!(
        "(topology + pair) / (topology + Δ⁴): {:.2}",
        (t + p) / (t + d)
    );
    println!("face-list pair / (topology + Δ⁴): {:.2}", f / (t + d));
    Ok(())
}
