//! Every scheme's assembly on small damaged meshes: no panic, no error once the topology is
//! built, and the operator contract of `beltrami_fuzz::check_operator` (finite values, zero
//! unusable rows, `L·1 = 0` on usable rows), Polthier's exact symmetry; curvature from each
//! operator is finite.
#![no_main]

use arbitrary::Arbitrary;
use beltrami::operator::{assemble_with_pattern, TwoRingPattern};
use beltrami::{assemble, curvature, Scheme, Topology};
use beltrami_fuzz::{check_operator, SmallMesh};
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
struct Input {
    mesh: SmallMesh,
    /// The exponent α of the edge-length umbrella, in sixteenths.
    alpha: i8,
}

fuzz_target!(|input: Input| {
    let Some(mesh) = input.mesh.mesh() else {
        return;
    };
    let Ok(topology) = Topology::new(&mesh) else {
        return;
    };
    let mut schemes = Scheme::ALL.to_vec();
    schemes.push(Scheme::UmbrellaEdge {
        alpha: f64::from(input.alpha) / 16.0,
    });
    for scheme in schemes {
        let op = assemble(&mesh, &topology, scheme)
            .unwrap_or_else(|e| panic!("{scheme}: assembly failed on a valid topology: {e}"));
        check_operator(&mesh, &op);
        if scheme == Scheme::Polthier {
            // ½(cot α + cot β) from bit-identical shared face quantities: exactly symmetric
            // between usable rows.
            let m = op.matrix();
            for i in (0..mesh.vertex_count()).filter(|&i| op.is_valid(i)) {
                let (cols, vals) = m.row(i);
                for (&j, &v) in cols.iter().zip(vals) {
                    if op.is_valid(j as usize) {
                        assert_eq!(
                            v,
                            m.get(j as usize, i),
                            "polthier: L[{i}][{j}] ≠ L[{j}][{i}]"
                        );
                    }
                }
            }
        }
        // Δᴬ and Δᴸ again on a held two-ring pattern: the same rows as the merged assembly.
        if scheme.has_two_ring_pattern() {
            let pattern = TwoRingPattern::new(&topology);
            let again = assemble_with_pattern(&mesh, &topology, scheme, &pattern)
                .unwrap_or_else(|e| panic!("{scheme}: assembly on a pattern failed: {e}"));
            assert_eq!(again.status(), op.status(), "{scheme}: statuses on a pattern");
            let (a, b) = (again.matrix(), op.matrix());
            assert_eq!(
                a.row_offsets(),
                b.row_offsets(),
                "{scheme}: pattern assembly"
            );
            assert_eq!(
                a.col_indices(),
                b.col_indices(),
                "{scheme}: pattern assembly"
            );
            for (x, y) in a.values().iter().zip(b.values()) {
                assert!(
                    (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                    "{scheme}: values on a pattern {x:e} vs {y:e}"
                );
            }
        }
        let h = curvature::mean_curvature(&mesh, &topology, &op)
            .unwrap_or_else(|e| panic!("{scheme}: mean curvature: {e}"));
        assert_eq!(h.len(), mesh.vertex_count());
        assert!(
            h.iter().all(|v| v.is_finite()),
            "{scheme}: a mean curvature is not finite"
        );
        let hn = curvature::mean_curvature_normal(&mesh, &op).expect("lengths agree");
        assert!(hn.iter().flatten().all(|v| v.is_finite()), "{scheme}: Hn");
    }
    let (k, usable) =
        curvature::gaussian_curvature(&mesh, &topology).expect("the topology is the mesh's");
    assert_eq!(k.len(), mesh.vertex_count());
    assert_eq!(usable.len(), mesh.vertex_count());
    for (i, (k, ok)) in k.iter().zip(&usable).enumerate() {
        assert!(!ok || k.is_finite(), "K at v{i} is usable but {k}");
    }
});
