//! `carina`: the command-line front end of the Carina digital twin.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
