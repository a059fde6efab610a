//! `tandem`: the binary. Everything it does is in the library (`src/lib.rs`), so that the
//! tests can introspect its flags.

fn main() -> std::process::ExitCode {
    tandem_cli::main()
}
