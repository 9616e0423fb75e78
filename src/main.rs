//! The `wgc-sumo` binary: parse arguments, run, turn errors into exit code 2.

mod cli;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    if let Err(e) = cli::run(cli) {
        eprintln!("wgc-sumo: error: {e:#}");
        std::process::exit(2);
    }
}
