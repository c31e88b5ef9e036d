//! Meshes built in code: the built-in default mesh of the CLI, the test catalogue and the benchmark
//! meshes. All closed shapes are oriented with outward normals.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::{add, norm, scale};
use crate::mesh::TriMesh;

fn mesh(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> TriMesh {
    TriMesh::new(positions, faces).expect("built-in shapes are valid")
}

/// A regular tetrahedron inscribed in the unit sphere.
pub fn tetrahedron() -> TriMesh {
    let s = 1.0 / 3f64.sqrt();
    mesh(
        vec![[s, s, s], [s, -s, -s], [-s, s, -s], [-s, -s, s]],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
}

/// The icosahedron inscribed in the sphere of radius `r`.
pub fn icosahedron(r: f64) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let positions = raw.iter().map(|&p| scale(p, r / norm(p))).collect();
    let faces = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    mesh(positions, faces)
}

/// 1-to-4 midpoint subdivision; new vertices are appended, old ones keep their index.
/// `project` maps each new midpoint (e.g. onto a sphere).
pub fn subdivide_midpoint(m: &TriMesh, project: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    let mut positions = m.positions().to_vec();
    let mut midpoint = std::collections::HashMap::new();
    let mut faces = Vec::with_capacity(m.face_count() * 4);
    let mut mid = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| -> u32 {
        let key = (a.min(b), a.max(b));
        *midpoint.entry(key).or_insert_with(|| {
            let p = scale(add(positions[a as usize], positions[b as usize]), 0.5);
            positions.push(project(p));
            (positions.len() - 1) as u32
        })
    };
    for &[a, b, c] in m.faces() {
        let ab = mid(a, b, &mut positions);
        let bc = mid(b, c, &mut positions);
        let ca = mid(c, a, &mut positions);
        faces.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    mesh(positions, faces)
}

/// An icosphere of radius `r`: the icosahedron subdivided `level` times, projected onto the sphere.
/// Vertices: `10·4^level + 2`.
pub fn icosphere(r: f64, level: usize) -> TriMesh {
    let mut m = icosahedron(r);
    for _ in 0..level {
        m = subdivide_midpoint(&m, |p| scale(p, r / norm(p)));
    }
    m
}

/// A UV sphere of radius `r` with `rings` latitude bands and `segments` longitudes (poles have
/// valence `segments`).
pub fn uv_sphere(r: f64, segments: usize, rings: usize) -> TriMesh {
    let mut positions = vec![[0.0, 0.0, r]];
    for i in 1..rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            positions.push([
                r * theta.sin() * phi.cos(),
                r * theta.sin() * phi.sin(),
                r * theta.cos(),
            ]);
        }
    }
    positions.push([0.0, 0.0, -r]);
    let south = (positions.len() - 1) as u32;
    let idx = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let mut faces = Vec::new();
    for j in 0..segments {
        faces.push([0, idx(1, j), idx(1, j + 1)]);
        faces.push([south, idx(rings - 1, j + 1), idx(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1));
            faces.push([a, c, d]);
            faces.push([a, d, b]);
        }
    }
    mesh(positions, faces)
}

/// A torus with tube centre radius `big_r` and tube radius `small_r`, `nu` segments around the
/// axis and `nv` around the tube; every quad split along the same diagonal, so the parameter domain
/// is three-directional and every vertex has valence 6 (Theorem 2.1's setting).
pub fn torus(big_r: f64, small_r: f64, nu: usize, nv: usize) -> TriMesh {
    torus_with(big_r, small_r, nu, nv, 0.0, None)
}

/// A torus whose vertices are jittered in parameter space by up to `jitter` of a cell and whose quads
/// are split along random diagonals (seeded): an irregular mesh of a surface with known curvature.
pub fn jittered_torus(
    big_r: f64,
    small_r: f64,
    nu: usize,
    nv: usize,
    jitter: f64,
    seed: u64,
) -> TriMesh {
    torus_with(big_r, small_r, nu, nv, jitter, Some(seed))
}

/// The parameters `(u, v)` of each vertex of [`torus`] / [`jittered_torus`] (same arguments).
pub fn torus_parameters(nu: usize, nv: usize, jitter: f64, seed: Option<u64>) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.unwrap_or(0));
    let tau = 2.0 * std::f64::consts::PI;
    let mut uv = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (du, dv) = if seed.is_some() && jitter > 0.0 {
                (
                    rng.gen_range(-jitter..jitter),
                    rng.gen_range(-jitter..jitter),
                )
            } else {
                (0.0, 0.0)
            };
            uv.push((
                tau * (i as f64 + du) / nu as f64,
                tau * (j as f64 + dv) / nv as f64,
            ));
        }
    }
    uv
}

fn torus_with(
    big_r: f64,
    small_r: f64,
    nu: usize,
    nv: usize,
    jitter: f64,
    seed: Option<u64>,
) -> TriMesh {
    let uv = torus_parameters(nu, nv, jitter, seed);
    let positions = uv
        .iter()
        .map(|&(u, v)| {
            let rr = big_r + small_r * v.cos();
            [rr * u.cos(), rr * u.sin(), small_r * v.sin()]
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed.unwrap_or(0) ^ 0x9e37_79b9);
    let idx = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            let flip = match seed {
                Some(_) => rng.gen_bool(0.5),
                None => true,
            };
            if flip {
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            } else {
                faces.push([a, b, d]);
                faces.push([b, c, d]);
            }
        }
    }
    mesh(positions, faces)
}

/// Exact mean curvature `H = (κ₁+κ₂)/2` of the torus at tube angle `v` (outward normal, positive on
/// the outer equator).
pub fn torus_mean_curvature(big_r: f64, small_r: f64, v: f64) -> f64 {
    (big_r + 2.0 * small_r * v.cos()) / (2.0 * small_r * (big_r + small_r * v.cos()))
}

/// Exact Gaussian curvature of the torus at tube angle `v`.
pub fn torus_gaussian_curvature(big_r: f64, small_r: f64, v: f64) -> f64 {
    v.cos() / (small_r * (big_r + small_r * v.cos()))
}

/// A flat `nx × ny` grid of unit cells in the plane z = 0, each square cut along one diagonal.
pub fn grid(nx: usize, ny: usize) -> TriMesh {
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push([i as f64, j as f64, 0.0]);
        }
    }
    let idx = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut faces = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            faces.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
            faces.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    mesh(positions, faces)
}

/// A flat grid like [`grid`] with interior vertices jittered by up to `jitter` and random diagonals.
pub fn jittered_grid(nx: usize, ny: usize, jitter: f64, seed: u64) -> TriMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            let interior = i > 0 && j > 0 && i < nx && j < ny;
            let (dx, dy) = if interior && jitter > 0.0 {
                (
                    rng.gen_range(-jitter..jitter),
                    rng.gen_range(-jitter..jitter),
                )
            } else {
                (0.0, 0.0)
            };
            positions.push([i as f64 + dx, j as f64 + dy, 0.0]);
        }
    }
    let idx = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut faces = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            if rng.gen_bool(0.5) {
                faces.extend_from_slice(&[[a, b, c], [a, c, d]]);
            } else {
                faces.extend_from_slice(&[[a, b, d], [b, c, d]]);
            }
        }
    }
    mesh(positions, faces)
}

/// A single one-ring fan: a centre vertex 0 at `[0, 0, height]` and `valence` neighbours on the unit
/// circle at z = 0 (an open mesh whose only interior vertex is the centre).
pub fn fan(valence: usize, height: f64) -> TriMesh {
    let mut positions = vec![[0.0, 0.0, height]];
    for k in 0..valence {
        let a = 2.0 * std::f64::consts::PI * k as f64 / valence as f64;
        positions.push([a.cos(), a.sin(), 0.0]);
    }
    let faces = (0..valence)
        .map(|k| [0, 1 + k as u32, 1 + ((k + 1) % valence) as u32])
        .collect();
    mesh(positions, faces)
}

/// A closed bipyramid: `segments ≥ 3` vertices on the unit circle at z = 0 (vertices `0..segments`),
/// then the apexes `[0, 0, 1]` and `[0, 0, −1]`. Every vertex's two-ring is the whole mesh, so rows of
/// two-ring operators are `segments + 2` long.
pub fn bipyramid(segments: usize) -> TriMesh {
    let mut positions: Vec<[f64; 3]> = (0..segments)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / segments as f64;
            [a.cos(), a.sin(), 0.0]
        })
        .collect();
    positions.extend([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]);
    let (m, top, bottom) = (segments as u32, segments as u32, segments as u32 + 1);
    let faces = (0..m)
        .flat_map(|k| {
            let next = (k + 1) % m;
            [[k, next, top], [next, k, bottom]]
        })
        .collect();
    mesh(positions, faces)
}

/// An open cone: apex at height `height` over a ring of `segments` vertices, with `rings` bands.
pub fn cone(segments: usize, rings: usize, height: f64) -> TriMesh {
    let mut positions = vec![[0.0, 0.0, height]];
    for r in 1..=rings {
        let t = r as f64 / rings as f64;
        for k in 0..segments {
            let a = 2.0 * std::f64::consts::PI * k as f64 / segments as f64;
            positions.push([t * a.cos(), t * a.sin(), height * (1.0 - t)]);
        }
    }
    let idx = |r: usize, k: usize| (1 + (r - 1) * segments + k % segments) as u32;
    let mut faces = Vec::new();
    for k in 0..segments {
        faces.push([0, idx(1, k), idx(1, k + 1)]);
    }
    for r in 1..rings {
        for k in 0..segments {
            faces.push([idx(r, k), idx(r + 1, k), idx(r + 1, k + 1)]);
            faces.push([idx(r, k), idx(r + 1, k + 1), idx(r, k + 1)]);
        }
    }
    mesh(positions, faces)
}

/// Scales every vertex of `m` by `(sx, sy, sz)` (an icosphere becomes an ellipsoid).
pub fn scaled(m: &TriMesh, s: [f64; 3]) -> TriMesh {
    let positions = m
        .positions()
        .iter()
        .map(|p| [p[0] * s[0], p[1] * s[1], p[2] * s[2]])
        .collect();
    mesh(positions, m.faces().to_vec())
}

/// The built-in default mesh of the CLI: a torus (R = 1, r = 0.6) with 96 × 48 cells, whose mean
/// curvature changes sign and is known in closed form.
pub fn default_mesh() -> TriMesh {
    torus(1.0, 0.6, 96, 48)
}

/// The exact mean curvature `H = (κ₁+κ₂)/2` at each vertex of [`default_mesh`].
pub fn default_mesh_mean_curvature() -> Vec<f64> {
    torus_parameters(96, 48, 0.0, None)
        .iter()
        .map(|&(_, v)| torus_mean_curvature(1.0, 0.6, v))
        .collect()
}

/// An irregular closed mesh of about `faces` triangles for benchmarks: a jittered torus with random
/// diagonals (seeded).
pub fn benchmark_mesh(faces: usize) -> TriMesh {
    let cells = (faces / 2).max(8);
    let nv = ((cells as f64 / 2.0).sqrt()).round().max(3.0) as usize;
    let nu = (cells / nv).max(3);
    jittered_torus(1.0, 0.4, nu, nv, 0.3, 7)
}
