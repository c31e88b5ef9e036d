//! The flows and hole filling for a few steps on small damaged meshes: no panic; on success every
//! position finite and the report one entry per step; on error (a typed one) the mesh left finite
//! at its last good positions; held vertices never move.
#![no_main]

use arbitrary::Arbitrary;
use beltrami::fairing::{fill_holes, Continuity, FairOptions};
use beltrami::flow::{evolve, Constraint, Flow, FlowOptions, Stepping};
use beltrami::{Scheme, Topology};
use beltrami_fuzz::SmallMesh;
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
struct Input {
    mesh: SmallMesh,
    flow: u8,
    scheme: u8,
    steps: u8,
    /// dt = 2^(dt_exponent / 4); `None` takes an arbitrary value (zero, negative, NaN, …).
    dt_exponent: Option<i8>,
    raw_dt: f64,
    explicit: bool,
    adaptive: bool,
    preserve_volume: bool,
    constraint: u8,
    fixed: Vec<bool>,
    /// Fill the holes instead of evolving the whole mesh.
    fill: bool,
    g1: bool,
}

fuzz_target!(|input: Input| {
    let Some(mut mesh) = input.mesh.mesh() else {
        return;
    };
    let Ok(topology) = Topology::new(&mesh) else {
        return;
    };
    let flow = Flow::ALL[input.flow as usize % Flow::ALL.len()];
    let scheme = Scheme::ALL[input.scheme as usize % Scheme::ALL.len()];
    let steps = 1 + input.steps as usize % 3;
    let dt = match input.dt_exponent {
        Some(e) => 2f64.powf(f64::from(e) / 4.0),
        None => input.raw_dt,
    };
    if input.fill {
        let mut options = FairOptions::default();
        // Half the inputs take the default steady-state fairing, the others one of the flows.
        options.flow = (input.steps % 2 == 1).then_some(flow);
        options.scheme = scheme;
        options.steps = steps;
        options.dt = if input.dt_exponent.is_some() { dt } else { 0.0 };
        options.continuity = if input.g1 {
            Continuity::G1
        } else {
            Continuity::G0
        };
        if let Ok(filled) = fill_holes(&mesh, &options) {
            let n = mesh.vertex_count();
            assert!(filled.vertex_count() >= n);
            assert_eq!(
                &filled.positions()[..n],
                mesh.positions(),
                "original vertices moved"
            );
            assert_eq!(
                &filled.faces()[..mesh.face_count()],
                mesh.faces(),
                "original faces"
            );
            assert!(filled.positions().iter().flatten().all(|v| v.is_finite()));
            let t = Topology::new(&filled).expect("a filled mesh is manifold");
            assert!(t.is_closed(), "holes left after filling");
        }
        return;
    }
    let mut options = FlowOptions::default();
    options.flow = flow;
    options.scheme = scheme;
    options.steps = steps;
    options.dt = dt;
    options.stepping = if input.explicit {
        Stepping::Explicit
    } else {
        Stepping::SemiImplicit
    };
    options.adaptive = input.adaptive;
    options.preserve_volume = input.preserve_volume;
    options.constraint = match input.constraint % 3 {
        0 => Constraint::Free,
        1 => Constraint::FixedBoundary,
        _ => Constraint::FixedBoundaryRing,
    };
    let n = mesh.vertex_count();
    let fixed: Vec<bool> = (0..n)
        .map(|i| input.fixed.get(i).copied().unwrap_or(false))
        .collect();
    let before = mesh.positions().to_vec();
    let result = evolve(&mut mesh, &topology, &options, Some(&fixed), &mut |_, _| {
        true
    });
    assert!(
        mesh.positions().iter().flatten().all(|v| v.is_finite()),
        "{} {scheme}: a non-finite position after {result:?}",
        flow.name()
    );
    for i in (0..n).filter(|&i| fixed[i]) {
        assert_eq!(mesh.positions()[i], before[i], "held vertex {i} moved");
    }
    if let Ok(report) = result {
        assert_eq!(report.steps_taken, steps);
        assert_eq!(report.energy.len(), steps + 1);
        assert_eq!(report.volume.len(), steps + 1);
        assert_eq!(report.area.len(), steps + 1);
        assert!(report.energy.iter().all(|e| e.is_finite()), "energy");
    }
});
