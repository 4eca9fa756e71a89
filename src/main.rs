fn main() -> std::process::ExitCode {
    mimesis::cli::main()
}
