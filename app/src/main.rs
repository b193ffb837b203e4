//! The `quadflat` binary: the playground window (with no subcommand, or `gui`) and the
//! headless CLI.

fn main() {
    // Ctrl-C: remove the temporary file of an output being written, so an interrupted run
    // leaves neither a partial output nor a temporary file; exit 130 as shells expect.
    let _ = ctrlc::set_handler(|| {
        quadflat::csv::remove_pending();
        std::process::exit(130);
    });
    let args: Vec<String> = std::env::args().collect();
    let mut out = std::io::stdout().lock();
    let mut err = std::io::stderr().lock();
    let code = quadflat::cli::run(args, &mut out, &mut err);
    std::process::exit(code);
}
