//! The `beltrami` command-line program: curvature, mesh information, the paper's convergence
//! experiment, smoothing and hole filling.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cli::quiet_on_closed_pipe();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
