//! The `quadflat` binary: the playground window (with no subcommand, or `gui`) and the
//! headless CLI.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut out = std::io::stdout().lock();
    let mut err = std::io::stderr().lock();
    let code = quadflat::cli::run(args, &mut out, &mut err);
    std::process::exit(code);
}
