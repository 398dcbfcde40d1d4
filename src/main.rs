//! The ecolap command line. No subcommand opens the desktop app.

mod cli;

use clap::Parser;

/// mimalloc keeps the pages it frees for the next allocation; glibc's malloc
/// gave the DP's large tables back to the OS and faulted them in afresh.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause once: a cause already quoted in the
/// message before it (as "{path}: cannot write file: {source}" does) is not
/// repeated.
fn message(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !out.contains(&c) {
            out.push_str(": ");
            out.push_str(&c);
        }
    }
    out
}
