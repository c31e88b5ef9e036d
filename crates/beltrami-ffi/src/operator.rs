//! Operator handles: assembly by scheme, gradients, CSR read-back, application, curvature.

use std::ffi::{c_char, CStr};

use super::beltrami_status::{self, BELTRAMI_INVALID_LENGTH, BELTRAMI_TOO_LARGE};
use super::mesh::{beltrami_mesh, invalid_option};
use super::{
    boundary, check_len, disjoint, handle, non_null, optional_output, output, release, span_of,
    Failure, FfiResult, Input, Output,
};
use beltrami::curvature;
use beltrami::operator::{self, gradient, jet, MassKind, MassMatrix, Operator, Scheme};

/// A discretization of the Laplace–Beltrami operator. The values are part of the ABI; the names are
/// the command line's `--scheme` names (see `beltrami_scheme_from_name`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_scheme {
    /// Δ¹, uniform weights: "umbrella-uniform".
    BELTRAMI_SCHEME_UMBRELLA_UNIFORM = 0,
    /// Δ¹, face-area weights: "umbrella-area".
    BELTRAMI_SCHEME_UMBRELLA_AREA = 1,
    /// Δ¹, edge length to the power `alpha`: "umbrella-edge".
    BELTRAMI_SCHEME_UMBRELLA_EDGE = 2,
    /// Δ¹, normalised cotangent weights: "umbrella-cot".
    BELTRAMI_SCHEME_UMBRELLA_COT = 3,
    /// Polthier's unnormalised cotangent weights: "polthier".
    BELTRAMI_SCHEME_POLTHIER = 4,
    /// Δ², Mayer: "mayer".
    BELTRAMI_SCHEME_MAYER = 5,
    /// Δ³, Desbrun et al.: "desbrun".
    BELTRAMI_SCHEME_DESBRUN = 6,
    /// Δ⁴, Meyer et al.: "meyer".
    BELTRAMI_SCHEME_MEYER = 7,
    /// Δᴬ over the averaged gradient: "averaged-gradient".
    BELTRAMI_SCHEME_AVERAGED_GRADIENT = 8,
    /// Δᴸ over the Loop limit gradient: "loop-gradient".
    BELTRAMI_SCHEME_LOOP_GRADIENT = 9,
    /// Δᴰ, direct: "direct".
    BELTRAMI_SCHEME_DIRECT = 10,
    /// Δᶠ, one-ring quadratic fitting: "fitting".
    BELTRAMI_SCHEME_FITTING = 11,
    /// Δᶠ fitted on the two-ring: "fitting-2ring".
    BELTRAMI_SCHEME_FITTING_2RING = 12,
    /// Per-vertex choice by the convergence theorems: "auto".
    BELTRAMI_SCHEME_AUTO = 13,
    /// The weighted quartic osculating jet on the two-ring: "jet".
    BELTRAMI_SCHEME_JET = 14,
}

/// A discrete surface gradient (`3N × N` operator, rows `3i, 3i+1, 3i+2` = x, y, z at vertex `i`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_gradient {
    /// ∇ᴬ, the area-averaged face gradient.
    BELTRAMI_GRADIENT_AVERAGED = 0,
    /// ∇ᴸ, the Loop limit gradient.
    BELTRAMI_GRADIENT_LOOP = 1,
}

/// The mass matrix `M` kept with the stiffness matrix `C` by `beltrami_operator_new_with_mass`.
/// The values are part of the ABI; the names are the command line's `--mass-kind` names.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum beltrami_mass_kind {
    /// The scheme's own: mixed for meyer, barycentric for desbrun, the identity for polthier, the
    /// cotangent weight sums for umbrella-cot (then `L = M⁻¹C` at the valid rows).
    BELTRAMI_MASS_KIND_SCHEME = 0,
    /// A third of each face's area to each corner (lumped): "barycentric".
    BELTRAMI_MASS_KIND_BARYCENTRIC = 1,
    /// The circumcentric Voronoi share of each corner (lumped): "voronoi".
    BELTRAMI_MASS_KIND_VORONOI = 2,
    /// Meyer et al.'s mixed Voronoi area (lumped): "mixed".
    BELTRAMI_MASS_KIND_MIXED = 3,
    /// The consistent P1 mass matrix, `A/6` on the diagonal and `A/12` off it (sparse): "galerkin".
    BELTRAMI_MASS_KIND_GALERKIN = 4,
}

/// A `beltrami_mass_kind` as it crosses the boundary (see [`RawScheme`]).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawMassKind(pub u32);

impl From<beltrami_mass_kind> for RawMassKind {
    fn from(k: beltrami_mass_kind) -> Self {
        RawMassKind(k as u32)
    }
}

/// The Rust mass kind for a C value (`None`: the scheme's own).
pub(crate) fn mass_kind_from_raw(raw: RawMassKind) -> FfiResult<Option<MassKind>> {
    use beltrami_mass_kind::*;
    Ok(match raw.0 {
        k if k == BELTRAMI_MASS_KIND_SCHEME as u32 => None,
        k if k == BELTRAMI_MASS_KIND_BARYCENTRIC as u32 => Some(MassKind::Barycentric),
        k if k == BELTRAMI_MASS_KIND_VORONOI as u32 => Some(MassKind::Voronoi),
        k if k == BELTRAMI_MASS_KIND_MIXED as u32 => Some(MassKind::Mixed),
        k if k == BELTRAMI_MASS_KIND_GALERKIN as u32 => Some(MassKind::Galerkin),
        k => {
            return Err(invalid_option(format!(
                "mass kind value {k} is not a beltrami_mass_kind"
            )))
        }
    })
}

/// A `beltrami_scheme` as it crosses the boundary: a 32-bit integer, checked before use so that a
/// value outside the enumeration is an error, not undefined behaviour. (The header shows it as
/// `beltrami_scheme`.)
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawScheme(pub u32);

/// A `beltrami_gradient` as it crosses the boundary (see [`RawScheme`]).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawGradient(pub u32);

// A C enum is `int`-sized on every supported ABI, like these integers.
const _: () = assert!(std::mem::size_of::<beltrami_scheme>() == std::mem::size_of::<RawScheme>());

impl From<beltrami_scheme> for RawScheme {
    fn from(s: beltrami_scheme) -> Self {
        RawScheme(s as u32)
    }
}

impl From<beltrami_gradient> for RawGradient {
    fn from(g: beltrami_gradient) -> Self {
        RawGradient(g as u32)
    }
}

const SCHEMES: [(beltrami_scheme, Scheme); 15] = {
    use beltrami_scheme::*;
    [
        (BELTRAMI_SCHEME_UMBRELLA_UNIFORM, Scheme::UmbrellaUniform),
        (BELTRAMI_SCHEME_UMBRELLA_AREA, Scheme::UmbrellaArea),
        (
            BELTRAMI_SCHEME_UMBRELLA_EDGE,
            Scheme::UmbrellaEdge { alpha: -1.0 },
        ),
        (BELTRAMI_SCHEME_UMBRELLA_COT, Scheme::UmbrellaCot),
        (BELTRAMI_SCHEME_POLTHIER, Scheme::Polthier),
        (BELTRAMI_SCHEME_MAYER, Scheme::Mayer),
        (BELTRAMI_SCHEME_DESBRUN, Scheme::Desbrun),
        (BELTRAMI_SCHEME_MEYER, Scheme::Meyer),
        (BELTRAMI_SCHEME_AVERAGED_GRADIENT, Scheme::AveragedGradient),
        (BELTRAMI_SCHEME_LOOP_GRADIENT, Scheme::LoopGradient),
        (BELTRAMI_SCHEME_DIRECT, Scheme::Direct),
        (BELTRAMI_SCHEME_FITTING, Scheme::Fitting),
        (BELTRAMI_SCHEME_FITTING_2RING, Scheme::Fitting2Ring),
        (BELTRAMI_SCHEME_AUTO, Scheme::Auto),
        (BELTRAMI_SCHEME_JET, Scheme::Jet),
    ]
};

/// The Rust scheme for a C value; `alpha` is used by the edge-length umbrella only.
pub(crate) fn scheme_from_raw(raw: RawScheme, alpha: f64) -> FfiResult<Scheme> {
    let scheme = SCHEMES
        .iter()
        .find(|(c, _)| *c as u32 == raw.0)
        .map(|&(_, s)| s)
        .ok_or_else(|| {
            invalid_option(format!("scheme value {} is not a beltrami_scheme", raw.0))
        })?;
    Ok(Scheme::from_name(scheme.name(), alpha)?)
}

/// The C value for a Rust scheme.
pub(crate) fn scheme_to_c(scheme: Scheme) -> FfiResult<beltrami_scheme> {
    SCHEMES
        .iter()
        .find(|(_, s)| s.name() == scheme.name())
        .map(|&(c, _)| c)
        .ok_or_else(|| invalid_option(format!("scheme '{scheme}' has no C value")))
}

/// Parses a command-line scheme name ("meyer", "fitting-2ring", …) into `*out`.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (unknown name; the message lists the
/// known ones).
///
/// # Safety
/// `name` must be a NUL-terminated string; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_scheme_from_name(
    name: *const c_char,
    out: *mut RawScheme,
) -> beltrami_status {
    boundary(|| {
        non_null(name, "name")?;
        non_null(out, "out")?;
        let name = unsafe { CStr::from_ptr(name) }
            .to_str()
            .map_err(|_| invalid_option("scheme name is not UTF-8"))?;
        let scheme = Scheme::from_name(name, -1.0)?;
        let c = scheme_to_c(scheme)?;
        unsafe { *out = c.into() };
        Ok(())
    })
}

/// An assembled operator (opaque): a sparse matrix and one status per vertex.
pub struct beltrami_operator {
    pub(crate) op: Operator,
    /// The [`beltrami_mesh::id`] of the mesh it was assembled on.
    pub(crate) mesh_id: u64,
}

/// Assembles the Laplace–Beltrami operator of `scheme` on `mesh` (`N × N`). `alpha` is the
/// exponent of `BELTRAMI_SCHEME_UMBRELLA_EDGE` (Fujiwara: −1) and ignored otherwise.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION`, `BELTRAMI_UNSUPPORTED`. Vertices
/// where the scheme is undefined are not errors: read `beltrami_operator_vertex_status`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_new(
    mesh: *const beltrami_mesh,
    scheme: RawScheme,
    alpha: f64,
    out: *mut *mut beltrami_operator,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        let scheme = scheme_from_raw(scheme, alpha)?;
        let op = operator::assemble(&mesh.mesh, &mesh.topology, scheme)?;
        let op = beltrami_operator {
            op,
            mesh_id: mesh.id,
        };
        unsafe { *out = Box::into_raw(Box::new(op)) };
        Ok(())
    })
}

/// The schemes with a stiffness/mass pair: the cotangent family.
const PAIR_SCHEMES: [Scheme; 4] = [
    Scheme::UmbrellaCot,
    Scheme::Polthier,
    Scheme::Desbrun,
    Scheme::Meyer,
];

/// Assembles the operator of `scheme` on `mesh`, as `beltrami_operator_new`, and keeps the
/// stiffness matrix `C` (the cotangent matrix of the whole mesh, boundary rows included; symmetric,
/// negative semi-definite) and the mass matrix `M` of `mass_kind`, read back with
/// `beltrami_operator_stiffness_csr`, `beltrami_operator_mass_csr` and
/// `beltrami_operator_mass_diagonal`. The operator's own matrix is the scheme's whatever
/// `mass_kind` is; with `BELTRAMI_MASS_KIND_SCHEME` it equals `M⁻¹C` at the valid rows.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION` (a value outside the
/// enumerations), `BELTRAMI_UNSUPPORTED` (a scheme outside the cotangent family: umbrella-cot,
/// polthier, desbrun, meyer).
///
/// # Safety
/// `mesh` must be a live handle; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_new_with_mass(
    mesh: *const beltrami_mesh,
    scheme: RawScheme,
    mass_kind: RawMassKind,
    out: *mut *mut beltrami_operator,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        let scheme = scheme_from_raw(scheme, -1.0)?;
        let kind = mass_kind_from_raw(mass_kind)?;
        if !PAIR_SCHEMES.contains(&scheme) {
            return Err(Failure::new(
                beltrami_status::BELTRAMI_UNSUPPORTED,
                format!(
                    "scheme '{scheme}' has no stiffness/mass pair; use umbrella-cot, polthier, \
                     desbrun or meyer"
                ),
            ));
        }
        let op = operator::assemble_with_pair(&mesh.mesh, &mesh.topology, scheme, kind)?;
        let op = beltrami_operator {
            op,
            mesh_id: mesh.id,
        };
        unsafe { *out = Box::into_raw(Box::new(op)) };
        Ok(())
    })
}

/// Assembles a discrete surface gradient (`3N × N`).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_OPTION`, `BELTRAMI_UNSUPPORTED`.
///
/// # Safety
/// `mesh` must be a live handle; `out` must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_gradient_new(
    mesh: *const beltrami_mesh,
    kind: RawGradient,
    out: *mut *mut beltrami_operator,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        non_null(out, "out")?;
        let op = match kind.0 {
            k if k == beltrami_gradient::BELTRAMI_GRADIENT_AVERAGED as u32 => {
                gradient::averaged_gradient(&mesh.mesh, &mesh.topology)?
            }
            k if k == beltrami_gradient::BELTRAMI_GRADIENT_LOOP as u32 => {
                gradient::loop_gradient(&mesh.mesh, &mesh.topology)?
            }
            k => {
                return Err(invalid_option(format!(
                    "gradient value {k} is not a beltrami_gradient"
                )))
            }
        };
        let op = beltrami_operator {
            op,
            mesh_id: mesh.id,
        };
        unsafe { *out = Box::into_raw(Box::new(op)) };
        Ok(())
    })
}

/// Releases an operator. NULL is accepted and ignored.
///
/// # Safety
/// `op` must be NULL or a handle from `beltrami_operator_new`/`beltrami_gradient_new` not yet freed.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_free(op: *mut beltrami_operator) {
    release(|| {
        if !op.is_null() {
            drop(unsafe { Box::from_raw(op) });
        }
    });
}

/// The matrix's shape and number of stored entries. Any out-pointer may be NULL to skip it.
///
/// # Safety
/// `op` must be a live handle; non-NULL out-pointers must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_dims(
    op: *const beltrami_operator,
    rows: *mut usize,
    cols: *mut usize,
    nnz: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let m = op.op.matrix();
        for (ptr, value, what) in [
            (rows, m.nrows(), "rows"),
            (cols, m.ncols(), "cols"),
            (nnz, m.nnz(), "nnz"),
        ] {
            if let Some(o) = unsafe { optional_output(ptr, 1, 1, what) }? {
                o[0] = value;
            }
        }
        Ok(())
    })
}

/// The largest count an exported index array can hold: row offsets and column indices are
/// `uint32_t`, as the mesh's vertex indices are.
pub(crate) fn index_u32(count: usize, what: &str) -> FfiResult<u32> {
    u32::try_from(count).map_err(|_| {
        Failure::new(
            BELTRAMI_TOO_LARGE,
            format!(
                "{what} is {count}, more than the {} that 32-bit indices hold",
                u32::MAX
            ),
        )
    })
}

/// Writes `m` in CSR form to the caller's buffers (any may be NULL) and its shape to the
/// out-pointers; nothing is written unless every check passed.
///
/// # Safety
/// As for [`beltrami_operator_csr`].
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn write_csr(
    m: &operator::SparseMatrix,
    row_offsets: *mut u32,
    row_offsets_len: usize,
    col_indices: *mut u32,
    col_indices_len: usize,
    values: *mut f64,
    values_len: usize,
    out_rows: *mut usize,
    out_cols: *mut usize,
    out_nnz: *mut usize,
) -> FfiResult {
    non_null(out_rows, "out_rows")?;
    non_null(out_cols, "out_cols")?;
    non_null(out_nnz, "out_nnz")?;
    let (rows, nnz) = (m.nrows(), m.nnz());
    index_u32(nnz, "the number of stored entries")?;
    index_u32(m.ncols(), "the number of columns")?;
    let ro = Output::check_optional(row_offsets, row_offsets_len, rows + 1, "row_offsets")?;
    let ci = Output::check_optional(col_indices, col_indices_len, nnz, "col_indices")?;
    let va = Output::check_optional(values, values_len, nnz, "values")?;
    disjoint(&[span_of(&ro), span_of(&ci), span_of(&va)], &[])?;
    // SAFETY: checked above; validity is the caller's contract.
    let (ro, ci, va) = unsafe {
        (
            ro.map(|o| o.slice()),
            ci.map(|o| o.slice()),
            va.map(|o| o.slice()),
        )
    };
    if let Some(o) = ro {
        o.copy_from_slice(m.row_offsets());
    }
    if let Some(o) = ci {
        o.copy_from_slice(m.col_indices());
    }
    if let Some(o) = va {
        o.copy_from_slice(m.values());
    }
    unsafe {
        *out_rows = rows;
        *out_cols = m.ncols();
        *out_nnz = nnz;
    }
    Ok(())
}

/// Copies the matrix in CSR form: `row_offsets` (`rows + 1`), `col_indices` and `values` (`nnz`
/// each; columns strictly increasing within a row), and its shape to `*out_rows`, `*out_cols`
/// and `*out_nnz`.
///
/// Two calls: with the three buffers NULL, only the shape is written; then pass buffers of those
/// lengths. Any buffer may be NULL to skip it.
///
/// Row offsets and column indices are both `uint32_t`: the mesh's own index type, half the memory
/// of `size_t`, and one index type as sparse libraries (faer, Eigen's `StorageIndex`, SciPy's
/// `int32` arrays) expect. A matrix with more than `UINT32_MAX` stored entries (a mesh of some
/// hundreds of millions of vertices) gives `BELTRAMI_TOO_LARGE` and writes nothing.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_TOO_LARGE`,
/// `BELTRAMI_INVALID_OPTION` (buffers that overlap).
///
/// # Safety
/// `op` must be a live handle; non-NULL buffers must hold their stated lengths; the out-pointers
/// must be writable.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_csr(
    op: *const beltrami_operator,
    row_offsets: *mut u32,
    row_offsets_len: usize,
    col_indices: *mut u32,
    col_indices_len: usize,
    values: *mut f64,
    values_len: usize,
    out_rows: *mut usize,
    out_cols: *mut usize,
    out_nnz: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        unsafe {
            write_csr(
                op.op.matrix(),
                row_offsets,
                row_offsets_len,
                col_indices,
                col_indices_len,
                values,
                values_len,
                out_rows,
                out_cols,
                out_nnz,
            )
        }
    })
}

/// The operator's kept pair, or `BELTRAMI_UNSUPPORTED` when it has none.
fn pair_of(op: &beltrami_operator) -> FfiResult<(&operator::SparseMatrix, &MassMatrix)> {
    match (op.op.stiffness(), op.op.mass()) {
        (Some(c), Some(m)) => Ok((c, m)),
        _ => Err(Failure::new(
            beltrami_status::BELTRAMI_UNSUPPORTED,
            "the operator keeps no stiffness/mass pair: assemble it with \
             beltrami_operator_new_with_mass",
        )),
    }
}

/// Copies the stiffness matrix `C` (`N × N`) in CSR form, with the arguments, the two-call rule
/// and the `uint32_t` arrays of `beltrami_operator_csr`.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_TOO_LARGE`,
/// `BELTRAMI_UNSUPPORTED` (the operator was not made by `beltrami_operator_new_with_mass`).
///
/// # Safety
/// As for `beltrami_operator_csr`.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_stiffness_csr(
    op: *const beltrami_operator,
    row_offsets: *mut u32,
    row_offsets_len: usize,
    col_indices: *mut u32,
    col_indices_len: usize,
    values: *mut f64,
    values_len: usize,
    out_rows: *mut usize,
    out_cols: *mut usize,
    out_nnz: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let (c, _) = pair_of(op)?;
        unsafe {
            write_csr(
                c,
                row_offsets,
                row_offsets_len,
                col_indices,
                col_indices_len,
                values,
                values_len,
                out_rows,
                out_cols,
                out_nnz,
            )
        }
    })
}

/// Copies the mass matrix `M` (`N × N`) in CSR form, for every kind: a lumped `M` has one stored
/// entry per row, its diagonal; the Galerkin one its full pattern. Arguments, two-call rule and
/// `uint32_t` arrays as for `beltrami_operator_csr`.
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_TOO_LARGE`,
/// `BELTRAMI_UNSUPPORTED` (the operator was not made by `beltrami_operator_new_with_mass`).
///
/// # Safety
/// As for `beltrami_operator_csr`.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_mass_csr(
    op: *const beltrami_operator,
    row_offsets: *mut u32,
    row_offsets_len: usize,
    col_indices: *mut u32,
    col_indices_len: usize,
    values: *mut f64,
    values_len: usize,
    out_rows: *mut usize,
    out_cols: *mut usize,
    out_nnz: *mut usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let (_, m) = pair_of(op)?;
        let m = m.to_sparse();
        unsafe {
            write_csr(
                &m,
                row_offsets,
                row_offsets_len,
                col_indices,
                col_indices_len,
                values,
                values_len,
                out_rows,
                out_cols,
                out_nnz,
            )
        }
    })
}

/// Copies the diagonal of a lumped mass matrix (`N` values; `out_len` must be `N`).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_UNSUPPORTED` (no pair
/// kept, or the Galerkin `M`, which is not diagonal: read it with `beltrami_operator_mass_csr`).
///
/// # Safety
/// `op` must be a live handle; `out` must hold `out_len` values.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_mass_diagonal(
    op: *const beltrami_operator,
    out: *mut f64,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let (_, m) = pair_of(op)?;
        let d = m.diagonal().ok_or_else(|| {
            Failure::new(
                beltrami_status::BELTRAMI_UNSUPPORTED,
                "the galerkin mass matrix is not diagonal: read it with \
                 beltrami_operator_mass_csr",
            )
        })?;
        let out = unsafe { output(out, out_len, d.len(), "out") }?;
        out.copy_from_slice(d);
        Ok(())
    })
}

/// `out = L f` for a scalar field: `f_len` must be the column count, `out_len` the row count.
/// `f` and `out` must not overlap (`BELTRAMI_INVALID_OPTION`).
///
/// # Safety
/// `op` must be a live handle; `f` and `out` must hold their stated lengths.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_apply(
    op: *const beltrami_operator,
    f: *const f64,
    f_len: usize,
    out: *mut f64,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let m = op.op.matrix();
        let f = Input::check(f, f_len, Some(m.ncols()), "f")?;
        let out = Output::check(out, out_len, m.nrows(), "out")?;
        disjoint(&[Some(out.span())], &[f.span()])?;
        // SAFETY: checked above; validity is the caller's contract.
        let (f, out) = unsafe { (f.slice(), out.slice()) };
        Ok(op.op.apply_into(f, out)?)
    })
}

/// `out = L x` for a field of 3-vectors, interleaved (x0 y0 z0 x1 …): `x_len` must be 3 × the column
/// count, `out_len` 3 × the row count. With `x` the positions, `out` is `Δx = −(κ₁+κ₂) n`.
/// `x` and `out` must not overlap (`BELTRAMI_INVALID_OPTION`).
///
/// # Safety
/// `op` must be a live handle; `x` and `out` must hold their stated lengths.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_apply_vec3(
    op: *const beltrami_operator,
    x: *const f64,
    x_len: usize,
    out: *mut f64,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let m = op.op.matrix();
        let x = Input::check(x, x_len, Some(3 * m.ncols()), "x")?;
        let out = Output::check(out, out_len, 3 * m.nrows(), "out")?;
        disjoint(&[Some(out.span())], &[x.span()])?;
        // SAFETY: checked above; validity is the caller's contract.
        let (x, out) = unsafe { (x.slice(), out.slice()) };
        // SAFETY: `[f64; 3]` has the layout of three f64s and f64's alignment; lengths are multiples of 3.
        let x3 = unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<[f64; 3]>(), x.len() / 3) };
        let out3 = unsafe {
            std::slice::from_raw_parts_mut(out.as_mut_ptr().cast::<[f64; 3]>(), out.len() / 3)
        };
        Ok(op.op.apply_vec3_into(x3, out3)?)
    })
}

/// One status per vertex (`N` values): below 16 the row is usable (0 = the scheme's formula;
/// 1–6 fallbacks and `auto` choices), 16 and above the row is zero (16 boundary, 17 near boundary,
/// 18 degenerate, 19 isolated, 20 non-manifold, 21 support too large: a two-ring scheme's ball of
/// more than 2,048 vertices). `beltrami_vertex_status_name` names them.
///
/// # Safety
/// `op` must be a live handle; `out` must hold `out_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn beltrami_operator_vertex_status(
    op: *const beltrami_operator,
    out: *mut u8,
    out_len: usize,
) -> beltrami_status {
    boundary(|| {
        let op = unsafe { handle(op, "op") }?;
        let out = unsafe { output(out, out_len, op.op.status().len(), "out") }?;
        for (o, s) in out.iter_mut().zip(op.op.status()) {
            *o = *s as u8;
        }
        Ok(())
    })
}

/// Curvature at every vertex from an `N × N` operator of this mesh; `n` must be `N`. Each output
/// may be NULL to skip it:
/// `mean` (`N`): `H = (κ₁+κ₂)/2`, positive on a sphere with outward normals;
/// `mean_normal` (`3N`): the mean curvature normal `½Δx`;
/// `gaussian` (`N`): angle defect over the mixed area (0 at boundary/degenerate vertices);
/// `status` (`N`): the operator's vertex status (rows with status ≥ 16 give 0 curvature).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH` (`n`, or the operator was assembled
/// on another mesh handle, or on this one before `beltrami_smooth`/`beltrami_fair_region` moved
/// it), `BELTRAMI_INVALID_OPTION` (a gradient operator, or outputs that overlap).
///
/// # Safety
/// `mesh` and `op` must be live handles; non-NULL outputs must hold their lengths.
#[no_mangle]
pub unsafe extern "C" fn beltrami_curvature(
    mesh: *const beltrami_mesh,
    op: *const beltrami_operator,
    mean: *mut f64,
    mean_normal: *mut f64,
    gaussian: *mut f64,
    status: *mut u8,
    n: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        let op = unsafe { handle(op, "op") }?;
        let nv = mesh.mesh.vertex_count();
        check_len("n", nv, n)?;
        let m = op.op.matrix();
        check_len("operator columns", nv, m.ncols())?;
        if op.mesh_id != mesh.id {
            return Err(Failure::new(
                BELTRAMI_INVALID_LENGTH,
                "the operator was assembled on another mesh (or on this one before its positions \
                 changed): assemble it on this mesh",
            ));
        }
        if m.nrows() != nv {
            return Err(invalid_option(format!(
                "operator is {}×{}, not a Laplacian of this mesh (a gradient?)",
                m.nrows(),
                m.ncols()
            )));
        }
        let mean = Output::check_optional(mean, n, n, "mean")?;
        let mean_normal = Output::check_optional(mean_normal, 3 * n, 3 * n, "mean_normal")?;
        let gaussian = Output::check_optional(gaussian, n, n, "gaussian")?;
        let status = Output::check_optional(status, n, n, "status")?;
        let spans = [&mean, &mean_normal, &gaussian].map(span_of);
        disjoint(&[spans[0], spans[1], spans[2], span_of(&status)], &[])?;
        // SAFETY: checked above; validity is the caller's contract.
        let [mean, mean_normal, gaussian] =
            [mean, mean_normal, gaussian].map(|o| o.map(|o| unsafe { o.slice() }));
        let status = status.map(|o| unsafe { o.slice() });
        // Compute everything before writing anything.
        // One product Δx serves both the normal and the signed value.
        let hn = match (&mean, &mean_normal) {
            (None, None) => None,
            _ => Some(curvature::mean_curvature_normal(&mesh.mesh, &op.op)?),
        };
        let h = match (&mean, &hn) {
            (Some(_), Some(hn)) => Some(curvature::signed_mean_curvature(&mesh.mesh, &op.op, hn)?),
            _ => None,
        };
        let k = gaussian
            .as_ref()
            .map(|_| curvature::gaussian_curvature(&mesh.mesh, &mesh.topology))
            .transpose()?
            .map(|(k, _)| k);
        if let (Some(o), Some(h)) = (mean, h) {
            o.copy_from_slice(&h);
        }
        if let (Some(o), Some(hn)) = (mean_normal, hn) {
            o.copy_from_slice(hn.as_flattened());
        }
        if let (Some(o), Some(k)) = (gaussian, k) {
            o.copy_from_slice(&k);
        }
        if let Some(o) = status {
            for (o, s) in o.iter_mut().zip(op.op.status()) {
                *o = *s as u8;
            }
        }
        Ok(())
    })
}

/// Principal curvatures at every vertex from the weighted quartic osculating jet on the two-ring
/// (the Rust API's `jet::principal_curvatures`); `n` must be `N`. Each output may be NULL to skip
/// it: `k1` and `k2` (`N` each, `k1 ≥ k2`; on a sphere of radius r with outward normals both are
/// 1/r), `d1` and `d2` (`3N` each, interleaved unit directions of `k1` and `k2`, `d2 = normal × d1`),
/// `normal` (`3N`, the fit's unit normal on the side of the mesh's orientation), `status` (`N`, as
/// `beltrami_operator_vertex_status`; vertices with status ≥ 16 hold zeros).
///
/// Errors: `BELTRAMI_NULL_ARGUMENT`, `BELTRAMI_INVALID_LENGTH`, `BELTRAMI_INVALID_OPTION` (outputs
/// that overlap).
///
/// # Safety
/// `mesh` must be a live handle; non-NULL outputs must hold their lengths.
#[no_mangle]
pub unsafe extern "C" fn beltrami_principal_curvatures(
    mesh: *const beltrami_mesh,
    k1: *mut f64,
    k2: *mut f64,
    d1: *mut f64,
    d2: *mut f64,
    normal: *mut f64,
    status: *mut u8,
    n: usize,
) -> beltrami_status {
    boundary(|| {
        let mesh = unsafe { handle(mesh, "mesh") }?;
        check_len("n", mesh.mesh.vertex_count(), n)?;
        let k1 = Output::check_optional(k1, n, n, "k1")?;
        let k2 = Output::check_optional(k2, n, n, "k2")?;
        let d1 = Output::check_optional(d1, 3 * n, 3 * n, "d1")?;
        let d2 = Output::check_optional(d2, 3 * n, 3 * n, "d2")?;
        let normal = Output::check_optional(normal, 3 * n, 3 * n, "normal")?;
        let status = Output::check_optional(status, n, n, "status")?;
        let fields = [k1, k2, d1, d2, normal];
        let mut spans: Vec<_> = fields.iter().map(span_of).collect();
        spans.push(span_of(&status));
        disjoint(&spans, &[])?;
        // SAFETY: checked above; validity is the caller's contract.
        let [k1, k2, d1, d2, normal] = fields.map(|o| o.map(|o| unsafe { o.slice() }));
        let status = status.map(|o| unsafe { o.slice() });
        let pc = jet::principal_curvatures(&mesh.mesh, &mesh.topology)?;
        for (o, v) in [(k1, &pc.k1), (k2, &pc.k2)] {
            if let Some(o) = o {
                o.copy_from_slice(v);
            }
        }
        for (o, v) in [(d1, &pc.d1), (d2, &pc.d2), (normal, &pc.normal)] {
            if let Some(o) = o {
                o.copy_from_slice(v.as_flattened());
            }
        }
        if let Some(o) = status {
            for (o, s) in o.iter_mut().zip(&pc.status) {
                *o = *s as u8;
            }
        }
        Ok(())
    })
}
