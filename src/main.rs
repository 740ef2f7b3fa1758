//! The `telligram` command line: generate calligrams headless, list prompts,
//! benchmark; with no arguments it opens the app.

mod cli;

fn main() {
    if let Err(e) = cli::run() {
        eprintln!("error: {}", telligram::one_line(e.as_ref()));
        std::process::exit(1);
    }
}
