//! Meshes with known curvature for `scripts/compare-curvature`, and beltrami's estimates on them.
//!
//! ```text
//! curvature_meshes write DIR       # DIR/<mesh>.off, DIR/<mesh>.exact.csv, DIR/meshes.csv
//! curvature_meshes estimate DIR [--study] [--repeat K]
//!                                  # DIR/<mesh>.<estimator>.csv, DIR/times-beltrami.csv
//! curvature_meshes large DIR [--faces N] [--repeat K]
//!                                  # shapes::benchmark_mesh(N) as DIR/positions.f64, DIR/faces.u32
//!                                  # (raw little-endian); prints the jet's best time as JSON
//! ```
//!
//! Every vertex lies exactly on its surface (the noisy meshes excepted, whose exact values are the
//! surface's before the noise), so the exact values are the surface's closed forms at the vertices.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use beltrami::geometry::{add, cross, dot, norm, scale, sub};
use beltrami::operator::fitting;
use beltrami::operator::jet::{self, JetOptions};
use beltrami::{assemble, curvature, shapes, Scheme, Topology, TriMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Exact differential quantities at one vertex.
#[derive(Clone, Copy)]
struct Exact {
    k1: f64,
    k2: f64,
    d1: [f64; 3],
    normal: [f64; 3],
}

struct Case {
    name: String,
    family: &'static str,
    level: usize,
    mesh: TriMesh,
    exact: Vec<Exact>,
}

const TORUS: (f64, f64) = (1.0, 0.4);
const AXES: [f64; 3] = [1.0, 0.75, 0.5];

fn torus_exact(u: f64, v: f64) -> Exact {
    let (big_r, r) = TORUS;
    Exact {
        k1: 1.0 / r,
        k2: v.cos() / (big_r + r * v.cos()),
        d1: [-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos()],
        normal: [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()],
    }
}

/// Principal curvatures of the ellipsoid Σ x_i²/a_i² = 1 at `p` from the implicit function's
/// gradient and Hessian: the shape operator is `P Hess P / ‖∇F‖` on the tangent plane.
fn ellipsoid_exact(p: [f64; 3]) -> Exact {
    let g = [
        2.0 * p[0] / (AXES[0] * AXES[0]),
        2.0 * p[1] / (AXES[1] * AXES[1]),
        2.0 * p[2] / (AXES[2] * AXES[2]),
    ];
    let gl = norm(g);
    let n = scale(g, 1.0 / gl);
    let seed = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t = sub(seed, scale(n, dot(seed, n)));
    let t1 = scale(t, 1.0 / norm(t));
    let t2 = cross(n, t1);
    let hess = |a: [f64; 3], b: [f64; 3]| {
        (0..3)
            .map(|k| 2.0 * a[k] * b[k] / (AXES[k] * AXES[k]))
            .sum::<f64>()
            / gl
    };
    let (s11, s12, s22) = (hess(t1, t1), hess(t1, t2), hess(t2, t2));
    let half = 0.5 * (s11 + s22);
    let disc = (0.25 * (s11 - s22).powi(2) + s12 * s12).sqrt();
    let k1 = half + disc;
    let v = if s12.abs() > 1e-14 {
        [s12, k1 - s11]
    } else if s11 >= s22 {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let d = add(scale(t1, v[0]), scale(t2, v[1]));
    Exact {
        k1,
        k2: half - disc,
        d1: scale(d, 1.0 / norm(d)),
        normal: n,
    }
}

fn sphere_exact(p: [f64; 3]) -> Exact {
    let r = norm(p);
    Exact {
        k1: 1.0 / r,
        k2: 1.0 / r,
        d1: [0.0; 3],
        normal: scale(p, 1.0 / r),
    }
}

/// Flips random edges whose two new triangles keep a minimum angle, do not fold against the
/// surface normal `normal_at`, and keep every valence within `valence`.
fn random_flips(
    mesh: &TriMesh,
    fraction: f64,
    valence: (usize, usize),
    min_angle_deg: f64,
    seed: u64,
    normal_at: impl Fn(usize) -> [f64; 3],
) -> TriMesh {
    let pos = mesh.positions().to_vec();
    let mut faces: Vec<[u32; 3]> = mesh.faces().to_vec();
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut val = vec![0usize; pos.len()];
    for (f, t) in faces.iter().enumerate() {
        for k in 0..3 {
            edge_faces
                .entry(key(t[k], t[(k + 1) % 3]))
                .or_default()
                .push(f);
            val[t[k] as usize] += 1;
        }
    }
    let mut edges: Vec<(u32, u32)> = edge_faces.keys().copied().collect();
    edges.sort_unstable();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let min_cos = min_angle_deg.to_radians().cos();
    let angle_ok = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        let corner = |p: [f64; 3], q: [f64; 3], r: [f64; 3]| {
            let (u, v) = (sub(q, p), sub(r, p));
            dot(u, v) / (norm(u) * norm(v)) < min_cos
        };
        corner(a, b, c) && corner(b, c, a) && corner(c, a, b)
    };
    for _pass in 0..3 {
        for idx in 0..edges.len() {
            if !rng.gen_bool(fraction) {
                continue;
            }
            let (a, b) = edges[idx];
            let Some(fs) = edge_faces.get(&(a, b)) else {
                continue;
            };
            if fs.len() != 2 {
                continue;
            }
            let (f1, f2) = (fs[0], fs[1]);
            // Orient: f1 holds a → b.
            let has =
                |t: [u32; 3], x: u32, y: u32| (0..3).any(|k| t[k] == x && t[(k + 1) % 3] == y);
            let (f1, f2) = if has(faces[f1], a, b) {
                (f1, f2)
            } else {
                (f2, f1)
            };
            let third = |t: [u32; 3], x: u32, y: u32| {
                *t.iter().find(|&&v| v != x && v != y).expect("triangle")
            };
            let c = third(faces[f1], a, b);
            let d = third(faces[f2], a, b);
            if c == d || edge_faces.contains_key(&key(c, d)) {
                continue;
            }
            if val[a as usize] <= valence.0
                || val[b as usize] <= valence.0
                || val[c as usize] >= valence.1
                || val[d as usize] >= valence.1
            {
                continue;
            }
            let (pa, pb, pc, pd) = (
                pos[a as usize],
                pos[b as usize],
                pos[c as usize],
                pos[d as usize],
            );
            let n1 = cross(sub(pd, pa), sub(pc, pa));
            let n2 = cross(sub(pb, pd), sub(pc, pd));
            let na = normal_at(a as usize);
            if dot(n1, na) <= 0.5 * norm(n1) || dot(n2, na) <= 0.5 * norm(n2) {
                continue;
            }
            if !angle_ok(pa, pd, pc) || !angle_ok(pd, pb, pc) {
                continue;
            }
            faces[f1] = [a, d, c];
            faces[f2] = [d, b, c];
            edge_faces.remove(&(a, b));
            edge_faces.insert(key(c, d), vec![f1, f2]);
            let mut retarget = |x: u32, y: u32, from: usize, to: usize| {
                if let Some(v) = edge_faces.get_mut(&key(x, y)) {
                    for f in v.iter_mut() {
                        if *f == from {
                            *f = to;
                        }
                    }
                }
            };
            retarget(a, d, f2, f1);
            retarget(b, c, f1, f2);
            val[a as usize] -= 1;
            val[b as usize] -= 1;
            val[c as usize] += 1;
            val[d as usize] += 1;
            edges[idx] = key(c, d);
        }
    }
    TriMesh::new(pos, faces).expect("flips keep the mesh valid")
}

/// An icosphere whose vertices are moved tangentially by up to `jitter` of an edge and put back
/// on the unit sphere, then flipped at random: irregular, with every vertex on the sphere.
fn irregular_sphere(level: usize, jitter: f64, seed: u64) -> TriMesh {
    let base = shapes::icosphere(1.0, level);
    let h = 1.1 / (1u32 << level) as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pos: Vec<[f64; 3]> = base
        .positions()
        .iter()
        .map(|&p| {
            let d = [
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            ];
            let q = add(p, scale(d, jitter * h));
            scale(q, 1.0 / norm(q))
        })
        .collect();
    let m = TriMesh::new(pos, base.faces().to_vec()).expect("same faces");
    let unit = m.positions().to_vec();
    random_flips(&m, 0.3, (4, 8), 20.0, seed ^ 7, |i| unit[i])
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let (big_r, r) = TORUS;
    for (level, nv) in [(1usize, 24usize), (2, 48), (3, 96)] {
        let nu = 2 * nv;
        let mesh = shapes::jittered_torus(big_r, r, nu, nv, 0.3, 19 + level as u64);
        let uv = shapes::torus_parameters(nu, nv, 0.3, Some(19 + level as u64));
        out.push(Case {
            name: format!("torus-{level}"),
            family: "torus",
            level,
            mesh,
            exact: uv.iter().map(|&(u, v)| torus_exact(u, v)).collect(),
        });
    }
    for level in 1..=3 {
        let sphere = irregular_sphere(level + 2, 0.3, 40 + level as u64);
        let mesh = shapes::scaled(&sphere, AXES);
        let exact = mesh
            .positions()
            .iter()
            .map(|&p| ellipsoid_exact(p))
            .collect();
        out.push(Case {
            name: format!("ellipsoid-{level}"),
            family: "ellipsoid",
            level,
            mesh,
            exact,
        });
    }
    {
        let (nu, nv) = (96, 48);
        let base = shapes::jittered_torus(big_r, r, nu, nv, 0.3, 77);
        let uv = shapes::torus_parameters(nu, nv, 0.3, Some(77));
        let exact: Vec<Exact> = uv.iter().map(|&(u, v)| torus_exact(u, v)).collect();
        let normals: Vec<[f64; 3]> = exact.iter().map(|e| e.normal).collect();
        let mesh = random_flips(&base, 0.6, (3, 12), 7.0, 78, |i| normals[i]);
        out.push(Case {
            name: "valence-3-12".into(),
            family: "valence",
            level: 0,
            mesh,
            exact,
        });
    }
    {
        let base = irregular_sphere(4, 0.3, 90);
        let mesh = add_normal_noise(&base, |_, p| scale(p, 1.0 / norm(p)), 1e-3, 91);
        let exact = base.positions().iter().map(|&p| sphere_exact(p)).collect();
        out.push(Case {
            name: "sphere-noise".into(),
            family: "noise",
            level: 0,
            mesh,
            exact,
        });
    }
    {
        let (nu, nv) = (96, 48);
        let base = shapes::jittered_torus(big_r, r, nu, nv, 0.3, 92);
        let uv = shapes::torus_parameters(nu, nv, 0.3, Some(92));
        let exact: Vec<Exact> = uv.iter().map(|&(u, v)| torus_exact(u, v)).collect();
        let normals: Vec<[f64; 3]> = exact.iter().map(|e| e.normal).collect();
        let mesh = add_normal_noise(&base, |i, _| normals[i], 1e-3 * big_r, 93);
        out.push(Case {
            name: "torus-noise".into(),
            family: "noise",
            level: 0,
            mesh,
            exact,
        });
    }
    out
}

/// Moves each vertex along its exact normal by a uniform amount in `[−amplitude, amplitude]`.
fn add_normal_noise(
    mesh: &TriMesh,
    normal: impl Fn(usize, [f64; 3]) -> [f64; 3],
    amplitude: f64,
    seed: u64,
) -> TriMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pos = mesh
        .positions()
        .iter()
        .enumerate()
        .map(|(i, &p)| add(p, scale(normal(i, p), amplitude * rng.gen_range(-1.0..1.0))))
        .collect();
    TriMesh::new(pos, mesh.faces().to_vec()).expect("same faces")
}

fn mean_edge(mesh: &TriMesh) -> f64 {
    let pos = mesh.positions();
    let mut total = 0.0;
    for t in mesh.faces() {
        for k in 0..3 {
            total += norm(sub(pos[t[k] as usize], pos[t[(k + 1) % 3] as usize]));
        }
    }
    total / (3 * mesh.face_count()) as f64
}

fn write_off(path: &Path, mesh: &TriMesh) {
    let mut s = String::new();
    writeln!(s, "OFF\n{} {} 0", mesh.vertex_count(), mesh.face_count()).unwrap();
    for p in mesh.positions() {
        writeln!(s, "{:?} {:?} {:?}", p[0], p[1], p[2]).unwrap();
    }
    for t in mesh.faces() {
        writeln!(s, "3 {} {} {}", t[0], t[1], t[2]).unwrap();
    }
    std::fs::write(path, s).expect("write OFF");
}

fn write_all(dir: &Path) {
    std::fs::create_dir_all(dir).expect("create output directory");
    let mut list =
        String::from("mesh,family,level,vertices,faces,mean_edge,min_valence,max_valence\n");
    for case in cases() {
        write_off(&dir.join(format!("{}.off", case.name)), &case.mesh);
        let mut s = String::from("vertex,H,K,k1,k2,d1x,d1y,d1z,nx,ny,nz\n");
        for (i, e) in case.exact.iter().enumerate() {
            writeln!(
                s,
                "{i},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                0.5 * (e.k1 + e.k2),
                e.k1 * e.k2,
                e.k1,
                e.k2,
                e.d1[0],
                e.d1[1],
                e.d1[2],
                e.normal[0],
                e.normal[1],
                e.normal[2]
            )
            .unwrap();
        }
        std::fs::write(dir.join(format!("{}.exact.csv", case.name)), s).expect("write exact");
        let topology = Topology::new(&case.mesh).expect("valid mesh");
        let valences: Vec<usize> = (0..case.mesh.vertex_count())
            .map(|i| topology.valence(i))
            .collect();
        writeln!(
            list,
            "{},{},{},{},{},{:?},{},{}",
            case.name,
            case.family,
            case.level,
            case.mesh.vertex_count(),
            case.mesh.face_count(),
            mean_edge(&case.mesh),
            valences.iter().min().unwrap(),
            valences.iter().max().unwrap()
        )
        .unwrap();
    }
    std::fs::write(dir.join("meshes.csv"), list).expect("write list");
}

/// One estimate per vertex: validity, H, K, κ₁, κ₂ and the direction of κ₁ (NaN when none).
struct Estimate {
    valid: Vec<bool>,
    h: Vec<f64>,
    k: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    d1: Vec<[f64; 3]>,
}

fn from_operator(mesh: &TriMesh, topology: &Topology, scheme: Scheme) -> Estimate {
    let op = assemble(mesh, topology, scheme).expect("assemble");
    let h = curvature::mean_curvature(mesh, topology, &op).expect("H");
    let (k, k_valid) = curvature::gaussian_curvature(mesh, topology).expect("K");
    let valid: Vec<bool> = op
        .status()
        .iter()
        .zip(&k_valid)
        .map(|(s, &kv)| s.is_valid() && kv)
        .collect();
    let disc: Vec<f64> = h
        .iter()
        .zip(&k)
        .map(|(h, k)| (h * h - k).max(0.0).sqrt())
        .collect();
    Estimate {
        k1: h.iter().zip(&disc).map(|(h, d)| h + d).collect(),
        k2: h.iter().zip(&disc).map(|(h, d)| h - d).collect(),
        d1: vec![[f64::NAN; 3]; mesh.vertex_count()],
        valid,
        h,
        k,
    }
}

fn from_jet(mesh: &TriMesh, topology: &Topology, options: &JetOptions) -> Estimate {
    let pc = jet::principal_curvatures_with(mesh, topology, options).expect("jet");
    Estimate {
        valid: pc.status.iter().map(|s| s.is_valid()).collect(),
        h: pc.mean,
        k: pc.gaussian,
        k1: pc.k1,
        k2: pc.k2,
        d1: pc.d1,
    }
}

fn estimate_all(dir: &Path, study: bool, repeat: usize) {
    let list = std::fs::read_to_string(dir.join("meshes.csv")).expect("run `write` first");
    let mut times = String::from("mesh,estimator,seconds\n");
    let mut estimators: Vec<(String, Option<Scheme>, JetOptions)> = vec![
        (
            "jet".into(),
            None,
            JetOptions {
                noise_adaptive: true,
                ..JetOptions::default()
            },
        ),
        ("jet-quartic".into(), None, JetOptions::default()),
        (
            "fitting".into(),
            Some(Scheme::Fitting),
            JetOptions::default(),
        ),
        (
            "fitting-2ring".into(),
            Some(Scheme::Fitting2Ring),
            JetOptions::default(),
        ),
        ("auto".into(), Some(Scheme::Auto), JetOptions::default()),
        ("meyer".into(), Some(Scheme::Meyer), JetOptions::default()),
    ];
    if study {
        for degree in 2..=4 {
            for rings in 2..=3 {
                for kernel in [None, Some(0.25), Some(0.4), Some(0.6), Some(1.0)] {
                    for refit_normal in [false, true] {
                        let name = format!(
                            "jet-d{degree}-r{rings}-{}-{}",
                            kernel.map_or("flat".to_string(), |k| format!("k{k}")),
                            if refit_normal { "refit" } else { "fan" }
                        );
                        estimators.push((
                            name,
                            None,
                            JetOptions {
                                degree,
                                rings,
                                kernel,
                                refit_normal,
                                noise_adaptive: false,
                            },
                        ));
                    }
                }
            }
        }
    }
    for line in list.lines().skip(1) {
        let name = line.split(',').next().expect("name");
        let mesh = beltrami::io::read(dir.join(format!("{name}.off"))).expect("read mesh");
        for (est, scheme, options) in &estimators {
            let mut best = f64::INFINITY;
            let mut result = None;
            for _ in 0..repeat.max(1) {
                let t0 = Instant::now();
                let topology = Topology::new(&mesh).expect("topology");
                let e = match scheme {
                    Some(s) => from_operator(&mesh, &topology, *s),
                    None => from_jet(&mesh, &topology, options),
                };
                best = best.min(t0.elapsed().as_secs_f64());
                result = Some(e);
            }
            let mut e = result.expect("ran once");
            if scheme == &Some(Scheme::Fitting) {
                // The one-ring fit's own principal directions (its curvatures are the operator's).
                let topology = Topology::new(&mesh).expect("topology");
                let pc = fitting::principal_curvatures(&mesh, &topology).expect("fit");
                e.d1 = pc.iter().map(|p| p.d1).collect();
            }
            writeln!(times, "{name},{est},{best:?}").unwrap();
            let mut s = String::from("vertex,valid,H,K,k1,k2,d1x,d1y,d1z\n");
            for i in 0..mesh.vertex_count() {
                writeln!(
                    s,
                    "{i},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                    e.valid[i] as u8,
                    e.h[i],
                    e.k[i],
                    e.k1[i],
                    e.k2[i],
                    e.d1[i][0],
                    e.d1[i][1],
                    e.d1[i][2]
                )
                .unwrap();
            }
            std::fs::write(dir.join(format!("{name}.{est}.csv")), s).expect("write estimate");
        }
    }
    std::fs::write(dir.join("times-beltrami.csv"), times).expect("write times");
}

/// CPU seconds used by this process so far (all threads), or NaN where not measured.
fn process_cpu_seconds() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid, writable timespec.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) } == 0 {
            return t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9;
        }
    }
    f64::NAN
}

/// Times topology + the jet's principal curvatures, and topology + the `jet` operator, on
/// `shapes::benchmark_mesh(faces)`, after writing the mesh for the peers: the least wall time over
/// the repeats, and the CPU time of that run (which other processes' load affects less).
fn time_large(dir: &Path, faces: usize, repeat: usize) {
    let mesh = shapes::benchmark_mesh(faces);
    std::fs::create_dir_all(dir).expect("create output directory");
    let pos: Vec<u8> = mesh
        .positions()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let tri: Vec<u8> = mesh
        .faces()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(dir.join("positions.f64"), pos).expect("write positions");
    std::fs::write(dir.join("faces.u32"), tri).expect("write faces");
    let (mut curv, mut curv_cpu, mut op) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let (mut noisy, mut noisy_cpu) = (f64::INFINITY, f64::INFINITY);
    let with_noise_choice = JetOptions {
        noise_adaptive: true,
        ..JetOptions::default()
    };
    for _ in 0..repeat.max(1) {
        let (t0, c0) = (Instant::now(), process_cpu_seconds());
        let topology = Topology::new(&mesh).expect("topology");
        let pc = jet::principal_curvatures(&mesh, &topology).expect("jet");
        curv = curv.min(t0.elapsed().as_secs_f64());
        curv_cpu = curv_cpu.min(process_cpu_seconds() - c0);
        assert_eq!(pc.k1.len(), mesh.vertex_count());
        drop(pc);
        let (t0, c0) = (Instant::now(), process_cpu_seconds());
        let topology = Topology::new(&mesh).expect("topology");
        let pc = jet::principal_curvatures_with(&mesh, &topology, &with_noise_choice).expect("jet");
        noisy = noisy.min(t0.elapsed().as_secs_f64());
        noisy_cpu = noisy_cpu.min(process_cpu_seconds() - c0);
        drop(pc);
        let t1 = Instant::now();
        let topology = Topology::new(&mesh).expect("topology");
        let o = jet::jet(&mesh, &topology).expect("jet operator");
        op = op.min(t1.elapsed().as_secs_f64());
        assert_eq!(o.status().len(), mesh.vertex_count());
    }
    println!(
        "{{\"faces\": {}, \"vertices\": {}, \"threads\": {}, \"jet_principal_s\": {curv:?}, \"jet_principal_cpu_s\": {curv_cpu:?}, \"jet_noise_s\": {noisy:?}, \"jet_noise_cpu_s\": {noisy_cpu:?}, \"jet_operator_s\": {op:?}}}",
        mesh.face_count(),
        mesh.vertex_count(),
        rayon::current_num_threads()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: curvature_meshes write DIR | estimate DIR [--study] [--repeat K] | large DIR [--faces N] [--repeat K]";
    let (Some(cmd), Some(dir)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let dir = PathBuf::from(dir);
    let study = args.iter().any(|a| a == "--study");
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|k| args.get(k + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    match cmd.as_str() {
        "write" => write_all(&dir),
        "estimate" => estimate_all(&dir, study, repeat),
        "large" => {
            let faces = args
                .iter()
                .position(|a| a == "--faces")
                .and_then(|k| args.get(k + 1))
                .and_then(|v| v.parse().ok())
                .unwrap_or(1_000_000);
            time_large(&dir, faces, repeat)
        }
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}
