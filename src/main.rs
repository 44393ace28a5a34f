use clap::Parser;

fn main() {
    let cli = stickleg::cli::Cli::parse();
    if let Err(e) = stickleg::cli::run(cli) {
        match &e {
            stickleg::cli::CliError::Input(msg) => eprintln!("error: {msg}"),
            stickleg::cli::CliError::Run(err) => eprintln!("error: {err:#}"),
            stickleg::cli::CliError::Mismatch(msg) => eprintln!("FAIL: {msg}"),
        }
        std::process::exit(e.exit_code());
    }
}
