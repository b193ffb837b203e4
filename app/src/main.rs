//! The `quadflat` binary: the playground window (with no arguments) and the headless CLI.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 1 {
        if let Err(e) = quadflat::gui::run_native() {
            eprintln!("error: cannot open the playground window: {e}");
            eprintln!("(the command line works without a display: `quadflat --help`)");
            std::process::exit(1);
        }
        return;
    }
    let mut out = std::io::stdout().lock();
    let mut err = std::io::stderr().lock();
    let code = quadflat::cli::run(args, &mut out, &mut err);
    std::process::exit(code);
}
