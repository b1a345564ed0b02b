//! The command-line interface (clap derive).
pub fn main() -> std::process::ExitCode {
    std::process::ExitCode::SUCCESS
}
