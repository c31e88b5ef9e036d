//! `beltrami curvature`. (Being written.)

/// Arguments of `beltrami curvature`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `beltrami curvature`.
pub fn run(_args: Args) -> beltrami::Result<()> {
    Err(beltrami::Error::Unsupported("'curvature' is not available yet".into()))
}
