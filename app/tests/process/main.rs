//! The `quadflat` binary as a process: its command line as a script or a shell runs it
//! (`cli`), the committed pictures against the sources that drew them (`pictures`), and its
//! window under Xvfb (`window`, ignored unless asked for: `tests/run.sh`
//! runs it with `--ignored window`). One test binary, linked once.

mod cli;
mod pictures;
mod window;
