//! The `roadvib` command.
fn main() -> std::process::ExitCode {
    roadvib_cli::main()
}
