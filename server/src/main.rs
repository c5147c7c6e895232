//! `asa`: the one binary of ASA. See `asa --help`.

fn main() -> std::process::ExitCode {
    asa_server::cli::main()
}
