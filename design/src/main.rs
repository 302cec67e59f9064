fn main() -> std::process::ExitCode {
    design::cli::main()
}
