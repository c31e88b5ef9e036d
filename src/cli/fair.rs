//! `beltrami fair`. (Being written.)

/// Arguments of `beltrami fair`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `beltrami fair`.
pub fn run(_args: Args) -> beltrami::Result<()> {
    Err(beltrami::Error::Unsupported("'fair' is not available yet".into()))
}
