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
    /// Render many images on one device: a JSON Lines manifest of jobs, or scenes with an output template
    Batch(cli::batch::Args),
    /// Per-pass GPU and host time of a scene, frame by frame; A/B comparisons (--compare)
    Profile(cli::profile::Args),
    /// Benchmarks (`illume bench perf`)
    #[command(subcommand)]
    Bench(cli::bench::Bench),
    /// List Vulkan devices and the limits and features illume relies on
    Info(cli::info::Args),
    /// What a glTF scene holds and what illume will do with it (meshes, materials, textures, lights, ignored features)
    Inspect(cli::inspect::Args),
    /// Sweep method × tessellation × specular × G-buffer layout: GPU time vs error, as CSV and chart
    Chart(cli::chart::Args),
    /// Run the stability suite (edge cases of the lighting equation and the shading methods): table, CSV, JSON
    Stability(cli::stability::Args),
}

/// clap's error on one line: the problem, what it names on the following lines (the missing
/// argument, the possible values, a "did you mean" tip), without the usage and help footer.
fn one_line(clap_message: &str) -> String {
    let kept: Vec<&str> = clap_message
        .lines()
        .take_while(|l| !(l.starts_with("Usage:") || l.starts_with("For more information")))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let text = kept.join(" ");
    let text = text.trim_start_matches("error: ");
    if text.is_empty() {
        "invalid arguments".into()
    } else {
        text.into()
    }
}

/// On SIGINT or SIGTERM: remove the image being written (its temporary file), then end the
/// process by the same signal with its default action, so the parent sees it (a shell reports 130
/// or 143). A thread waits for the signal, because removing files is not async-signal-safe.
fn remove_temporaries_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            illume::output::remove_temporaries();
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
    });
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    remove_temporaries_on_signals();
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
            eprintln!("illume: {} (see --help)", one_line(&e.to_string()));
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        // The batch has its own exit statuses (some images failed, the device failed).
        Command::Batch(args) => std::process::exit(cli::batch::run(args)),
        Command::Render(args) => cli::render::run(args),
        Command::Info(args) => cli::info::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Bench(b) => cli::bench::run(b),
        Command::Chart(args) => cli::chart::run(args),
        Command::Profile(args) => cli::profile::run(args),
        Command::Stability(args) => cli::stability::run(args),
    };
    if let Err(e) = result {
        // One line: the chain of causes joined, so scripts can grep it.
        eprintln!("illume: {}", illume::scene::printable(&format!("{e:#}").replace('\n', " ")));
        std::process::exit(1);
    }
}
