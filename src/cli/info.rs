//! `beltrami info`. (Being written.)

/// Arguments of `beltrami info`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `beltrami info`.
pub fn run(_args: Args) -> beltrami::Result<()> {
    Err(beltrami::Error::Unsupported("'info' is not available yet".into()))
}
