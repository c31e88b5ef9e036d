//! Timings of topology construction, Δ⁴ and Δᶠ assembly and operator application on
//! `shapes::benchmark_mesh`, plus the machine's memory bandwidth measured by a large copy in the same
//! process, printed as one JSON object. `scripts/bench-vs-libigl` runs it next to libigl.
//!
//! ```text
//! cargo run --release --example bench_assembly -- [--faces N] [--repeat K] [--write-mesh DIR]
//! ```
//! `--write-mesh DIR` also writes the mesh as raw little-endian arrays `DIR/positions.f64`
//! (N×3) and `DIR/faces.u32` (F×3) so another program can time itself on the very same mesh.

use std::time::Instant;

use beltrami::{assemble, shapes, Scheme, Topology};
use rayon::prelude::*;

fn seconds<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, f64) {
    let mut times: Vec<f64> = (0..repeat)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(f());
            t0.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (times[0], times[times.len() / 2])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut faces = 1_000_000usize;
    let mut repeat = 7usize;
    let mut write_mesh: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--faces" => faces = args.next().ok_or("--faces needs a value")?.parse()?,
            "--repeat" => repeat = args.next().ok_or("--repeat needs a value")?.parse()?,
            "--write-mesh" => write_mesh = Some(args.next().ok_or("--write-mesh needs a dir")?),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let repeat = repeat.max(1);
    let mesh = shapes::benchmark_mesh(faces);
    if let Some(dir) = &write_mesh {
        std::fs::create_dir_all(dir)?;
        let p: Vec<u8> = mesh
            .positions()
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let f: Vec<u8> = mesh
            .faces()
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        std::fs::write(format!("{dir}/positions.f64"), p)?;
        std::fs::write(format!("{dir}/faces.u32"), f)?;
    }

    let (topo_min, topo_med) = seconds(repeat, || Topology::new(&mesh).expect("valid mesh"));
    let topology = Topology::new(&mesh)?;
    let (meyer_min, meyer_med) = seconds(repeat, || {
        assemble(&mesh, &topology, Scheme::Meyer).expect("assembles")
    });
    let (both_min, both_med) = seconds(repeat, || {
        let t = Topology::new(&mesh).expect("valid mesh");
        assemble(&mesh, &t, Scheme::Meyer).expect("assembles")
    });
    // Δᶠ takes about ten times Δ⁴: a few repeats are enough.
    let (fitting_min, _) = seconds(repeat.min(3), || {
        assemble(&mesh, &topology, Scheme::Fitting).expect("assembles")
    });
    let op = assemble(&mesh, &topology, Scheme::Meyer)?;
    let mut out = vec![[0.0; 3]; mesh.vertex_count()];
    let apply_repeat = repeat * 10;
    let (apply_min, apply_med) = seconds(apply_repeat, || {
        op.apply_vec3_into(mesh.positions(), &mut out)
            .expect("lengths match")
    });
    // Bytes the product must move at least once: the CSR arrays, X read, Y written.
    let m = op.matrix();
    let apply_bytes =
        std::mem::size_of_val(m.row_offsets()) + m.nnz() * (4 + 8) + 2 * mesh.vertex_count() * 24;

    // Bandwidth: copy 256 MiB, single-threaded and split over the thread pool; count read + write.
    let words = 32 << 20;
    let src: Vec<u64> = (0..words as u64).collect();
    let mut dst = vec![0u64; words];
    let (copy1, _) = seconds(repeat, || dst.copy_from_slice(&src));
    let chunk = words / rayon::current_num_threads().max(1) / 4;
    let (copyn, _) = seconds(repeat, || {
        dst.par_chunks_mut(chunk)
            .zip(src.par_chunks(chunk))
            .for_each(|(d, s)| d.copy_from_slice(s))
    });
    let copy_bytes = (2 * words * 8) as f64;
    let bandwidth = copy_bytes / copy1.min(copyn);
    let apply_bandwidth = apply_bytes as f64 / apply_min;

    println!(
        "{{\"faces\": {}, \"vertices\": {}, \"nnz\": {}, \"threads\": {}, \
         \"topology_s\": {topo_min:.6}, \"topology_median_s\": {topo_med:.6}, \
         \"meyer_assembly_s\": {meyer_min:.6}, \"meyer_assembly_median_s\": {meyer_med:.6}, \
         \"topology_plus_meyer_s\": {both_min:.6}, \"topology_plus_meyer_median_s\": {both_med:.6}, \
         \"fitting_assembly_s\": {fitting_min:.6}, \
         \"apply_vec3_s\": {apply_min:.6}, \"apply_vec3_median_s\": {apply_med:.6}, \
         \"apply_bytes\": {apply_bytes}, \"apply_bandwidth_gbs\": {:.3}, \
         \"copy_single_gbs\": {:.3}, \"copy_parallel_gbs\": {:.3}, \"bandwidth_gbs\": {:.3}, \
         \"apply_fraction_of_bandwidth\": {:.3}}}",
        mesh.face_count(),
        mesh.vertex_count(),
        m.nnz(),
        rayon::current_num_threads(),
        apply_bandwidth / 1e9,
        copy_bytes / copy1 / 1e9,
        copy_bytes / copyn / 1e9,
        bandwidth / 1e9,
        apply_bandwidth / bandwidth,
    );
    Ok(())
}
