//! `carina`: the command-line front end of the Carina digital twin.

mod cli;
mod scripted;
mod trial;

fn main() -> std::process::ExitCode {
    cli::main()
}
