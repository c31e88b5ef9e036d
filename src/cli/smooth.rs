//! `beltrami smooth`. (Being written.)

/// Arguments of `beltrami smooth`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `beltrami smooth`.
pub fn run(_args: Args) -> beltrami::Result<()> {
    Err(beltrami::Error::Unsupported("'smooth' is not available yet".into()))
}
