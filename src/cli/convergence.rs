//! `beltrami convergence`. (Being written.)

/// Arguments of `beltrami convergence`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `beltrami convergence`.
pub fn run(_args: Args) -> beltrami::Result<()> {
    Err(beltrami::Error::Unsupported("'convergence' is not available yet".into()))
}
