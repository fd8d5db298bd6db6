use std::process::ExitCode;

fn main() -> ExitCode {
    tilth::cli::main()
}
