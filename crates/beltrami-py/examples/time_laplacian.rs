//! Times what `beltrami.laplacian(mesh)` does, in Rust alone, for `scripts/bench-python`: Meyer's Δ
//! on the mesh the benchmark wrote (raw little-endian `f64` positions and `u32` triangles), its
//! connectivity built once. Prints the median of the runs in seconds.
//!   time_laplacian POSITIONS.f64 TRIANGLES.u32 RUNS

use std::time::Instant;

fn read<const N: usize>(path: &str) -> Result<Vec<[u8; N]>, std::io::Error> {
    let bytes = std::fs::read(path)?;
    Ok(bytes
        .chunks_exact(N)
        .map(|c| c.try_into().expect("chunk of N"))
        .collect())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [positions, triangles, runs] = &args[..] else {
        return Err("usage: time_laplacian POSITIONS.f64 TRIANGLES.u32 RUNS".into());
    };
    let coordinates: Vec<f64> = read::<8>(positions)?
        .into_iter()
        .map(f64::from_le_bytes)
        .collect();
    let indices: Vec<u32> = read::<4>(triangles)?
        .into_iter()
        .map(u32::from_le_bytes)
        .collect();
    let mesh = beltrami::TriMesh::from_flat(&coordinates, &indices)?;
    let topology = beltrami::Topology::new(&mesh)?;
    let runs: usize = runs.parse()?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        let op = beltrami::assemble(&mesh, &topology, beltrami::Scheme::Meyer)?;
        std::hint::black_box(op.matrix().nnz());
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!("{:.6}", times[times.len() / 2]);
    Ok(())
}
