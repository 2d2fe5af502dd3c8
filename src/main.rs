fn main() -> std::process::ExitCode {
    heterosph::cli::main()
}
