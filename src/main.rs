//! Thin entry point: parse the command line and hand over.

fn main() -> std::process::ExitCode {
    zonoplan::cli::main()
}
