//! The `gaitcap` command: a shim over [`gaitcap::cli::main`].

fn main() -> std::process::ExitCode {
    gaitcap::cli::main(std::env::args_os())
}
