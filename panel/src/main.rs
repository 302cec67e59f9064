fn main() -> std::process::ExitCode {
    panel::cli::main()
}
