//! The `illume` command line. Each subcommand lives in src/cli/<name>.rs (of crates/cli); this file only parses.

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
    /// Per-pass GPU and host time of a scene, frame by frame; A/B comparisons (--compare)
    Profile(cli::profile::Args),
    /// Benchmarks (`illume bench perf`)
    #[command(subcommand)]
    Bench(cli::bench::Bench),
    /// List Vulkan devices and the limits and features illume relies on
    Info(cli::info::Args),
    /// Sweep method × tessellation × specular × G-buffer layout: GPU time vs error, as CSV and chart
    Chart(cli::chart::Args),
    /// Run the stability suite (edge cases of the lighting equation and the shading methods): table, CSV, JSON
    Stability(cli::stability::Args),
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp
                    | clap::error::ErrorKind::DisplayVersion
                    | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        Err(e) => {
            // clap's message is several lines (usage, hints); the first names the problem.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ");
            eprintln!("illume: {first} (see --help)");
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args),
        Command::Info(args) => cli::info::run(args),
        Command::Bench(b) => cli::bench::run(b),
        Command::Chart(args) => cli::chart::run(args),
        Command::Profile(args) => cli::profile::run(args),
        Command::Stability(args) => cli::stability::run(args),
    };
    if let Err(e) = result {
        // One line: the chain of causes joined, so scripts can grep it.
        eprintln!("illume: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}
