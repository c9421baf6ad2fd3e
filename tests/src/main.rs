//! The `roadvib` command, built inside the system-test package so that the
//! tests can spawn it (see Cargo.toml).
fn main() -> std::process::ExitCode {
    roadvib_cli::main()
}
