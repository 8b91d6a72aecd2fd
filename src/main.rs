//! The `illume` command line. Each subcommand lives in src/cli/<name>.rs; this file only parses.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "illume", version, about = "Headless Vulkan deferred shading engine (raw ash, lavapipe-friendly)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a glTF scene to PNG or EXR
    Render(cli::render::Args),
    /// List Vulkan devices and the limits and features illume relies on
    Info(cli::info::Args),
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let result = match Cli::parse().command {
        Command::Render(args) => cli::render::run(args),
        Command::Info(args) => cli::info::run(args),
    };
    if let Err(e) = result {
        // One line: the chain of causes joined, so scripts can grep it.
        eprintln!("illume: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}
