//! The crate's one error type. Every variant names the element at fault so a caller can point at it.

/// Everything that can go wrong in beltrami. Public functions return it instead of panicking.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The mesh has no vertices or no faces.
    #[error("the mesh is empty ({vertices} vertices, {faces} faces)")]
    EmptyMesh {
        /// Number of vertices given.
        vertices: usize,
        /// Number of faces given.
        faces: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but the mesh has {vertex_count} vertices")]
    IndexOutOfBounds {
        /// The offending face.
        face: usize,
        /// The index it holds.
        vertex: usize,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// The offending face.
        face: usize,
        /// The repeated vertex.
        vertex: usize,
    },
    /// A coordinate (or a value of a field) is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteCoordinate {
        /// The offending vertex.
        vertex: usize,
    },
    /// A triangle has zero area (its corners are collinear or coincide).
    #[error("face {face} has zero area")]
    DegenerateTriangle {
        /// The offending face.
        face: usize,
    },
    /// Two faces have the same three vertices.
    #[error("face {face} duplicates face {first}")]
    DuplicateFace {
        /// The later of the two faces.
        face: usize,
        /// The face it repeats.
        first: usize,
    },
    /// An edge is shared by more than two faces.
    #[error("edge ({a}, {b}) is shared by more than two faces")]
    NonManifoldEdge {
        /// One end of the edge.
        a: usize,
        /// The other end.
        b: usize,
    },
    /// Two faces traverse an edge in the same direction: their orientations disagree.
    #[error("faces {face} and {other} traverse edge ({a}, {b}) in the same direction: inconsistent orientation")]
    InconsistentOrientation {
        /// Start of the directed edge.
        a: usize,
        /// End of the directed edge.
        b: usize,
        /// The first face using it.
        other: usize,
        /// The second face using it.
        face: usize,
    },
    /// The faces around a vertex form more than one fan (a "bow-tie" vertex).
    #[error("vertex {vertex} is non-manifold: its faces form {fans} separate fans")]
    NonManifoldVertex {
        /// The offending vertex.
        vertex: usize,
        /// How many fans meet there.
        fans: usize,
    },
    /// An array given by the caller has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// An option or scheme name is not valid.
    #[error("invalid {name}: {message}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A mesh file could not be parsed.
    #[error("{format} parse error at {location}: {message}")]
    Parse {
        /// The file format ("OBJ", "PLY", "OFF", "STL").
        format: &'static str,
        /// Where: "line 12" or "byte 4096".
        location: String,
        /// What was wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("I/O error on {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A sparse factorisation failed (the system is singular or not positive definite).
    #[error("sparse factorisation failed: {message}")]
    FactorizationFailed {
        /// The solver's message.
        message: String,
    },
    /// A flow step produced non-finite positions, or an unstable jump.
    #[error(
        "flow diverged at step {step}: {reason}; try a time step of at most {suggested_dt:.3e}"
    )]
    Diverged {
        /// The step (0-based) that failed.
        step: usize,
        /// What was observed.
        reason: String,
        /// A time step that should be stable.
        suggested_dt: f64,
    },
    /// The computation was cancelled by the caller's progress callback.
    #[error("cancelled by the caller at step {step}")]
    Cancelled {
        /// The step at which it stopped.
        step: usize,
    },
    /// The mesh lacks something the operation needs (for example a boundary to fill).
    #[error("{0}")]
    Unsupported(String),
    /// An external library (OpenSubdiv, OpenMesh) refused the input or failed.
    #[error("{library}: {message}")]
    External {
        /// The library's name.
        library: &'static str,
        /// What it reported.
        message: String,
    },
}

/// `Result` with the crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The item of `all` whose `name_of` is `name`, else [`Error::InvalidOption`] for `option`
/// listing every known name: one parser for every enum chosen by name on the command line.
pub(crate) fn find_by_name<T: Copy>(
    all: impl Iterator<Item = T> + Clone,
    name_of: impl Fn(T) -> &'static str,
    option: &'static str,
    name: &str,
) -> Result<T> {
    all.clone()
        .find(|&item| name_of(item) == name)
        .ok_or_else(|| Error::InvalidOption {
            name: option,
            message: format!(
                "unknown {} '{name}'; known: {}",
                option.replace('-', " "),
                all.map(name_of).collect::<Vec<_>>().join(", ")
            ),
        })
}

/// [`Error::LengthMismatch`] for `what` unless `found == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}
