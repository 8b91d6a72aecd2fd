//! Command lines made from the profile's own: the flags as given (to start child processes with),
//! and a `--compare` side's option string read as the profile's scene flags on top of the ones
//! given before it. Everything goes through clap, so a side accepts exactly what `illume profile`
//! accepts and fails with clap's message.

use crate::cli::SceneArgs;
use clap::parser::ValueSource;
use clap::{ArgAction, ArgMatches, Args as _, Command, CommandFactory as _, FromArgMatches as _};
use std::ffi::OsString;

/// The `illume profile` arguments of this process, as clap matched them.
pub fn profile_matches() -> anyhow::Result<ArgMatches> {
    let all = crate::Cli::command().try_get_matches_from(std::env::args_os())?;
    all.subcommand_matches("profile").cloned().ok_or_else(|| anyhow::anyhow!("not an `illume profile` command line"))
}

/// The tokens that give `matches` its command-line values for the arguments of `command` that
/// `keep` accepts: `--name=value` per value, `--name` for a switch, positionals last after `--`.
pub fn tokens(command: &Command, matches: &ArgMatches, keep: impl Fn(&str) -> bool) -> Vec<OsString> {
    let (mut flags, mut positionals) = (Vec::new(), Vec::new());
    for arg in command.get_arguments() {
        let id = arg.get_id().as_str();
        if !keep(id) || matches.value_source(id) != Some(ValueSource::CommandLine) {
            continue;
        }
        let values: Vec<OsString> = matches.get_raw(id).map(|v| v.map(OsString::from).collect()).unwrap_or_default();
        match (arg.get_long(), arg.get_action()) {
            (None, _) => positionals.extend(values),
            (Some(long), ArgAction::SetTrue) => flags.push(OsString::from(format!("--{long}"))),
            (Some(long), _) => flags.extend(values.into_iter().map(|v| {
                let mut t = OsString::from(format!("--{long}="));
                t.push(v);
                t
            })),
        }
    }
    if !positionals.is_empty() {
        flags.push("--".into());
        flags.extend(positionals);
    }
    flags
}

/// The scene flags alone, as a parser of their own.
#[derive(clap::Parser)]
#[command(no_binary_name = true)]
struct SceneOnly {
    #[command(flatten)]
    scene: SceneArgs,
}

fn scene_command() -> Command {
    SceneArgs::augment_args(Command::new("scene").no_binary_name(true))
}

/// The scene flags the profile was given, as tokens.
pub fn scene_tokens(profile: &ArgMatches) -> Vec<OsString> {
    let scene = scene_command();
    let ids: Vec<String> = scene.get_arguments().map(|a| a.get_id().to_string()).collect();
    tokens(&scene, profile, |id| ids.iter().any(|s| s == id))
}

/// One `--compare` side: `text` split like a shell would, each flag it names replacing the
/// profile's own, the rest as the profile has them.
pub fn side(label: &str, text: &str, profile: &ArgMatches) -> anyhow::Result<(SceneArgs, Vec<OsString>)> {
    let words = shlex::split(text).ok_or_else(|| anyhow::anyhow!("--compare {label} {text:?}: unbalanced quotes"))?;
    let one_line = |e: clap::Error| {
        let text = e.to_string();
        let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ").to_string();
        anyhow::anyhow!("--compare {label} {:?}: {first}", words.join(" "))
    };
    let own = scene_command().try_get_matches_from(&words).map_err(one_line)?;
    let scene = scene_command();
    let mine = |id: &str| own.value_source(id) == Some(ValueSource::CommandLine);
    let mut merged = tokens(&scene, profile, |id| !mine(id));
    let theirs = tokens(&scene, &own, mine);
    // Flags before the `--` that starts the positionals.
    let at = merged.iter().position(|t| t == "--").unwrap_or(merged.len());
    let theirs_flags = theirs.iter().take_while(|t| *t != "--").cloned();
    merged.splice(at..at, theirs_flags.collect::<Vec<_>>());
    if let Some(p) = theirs.iter().position(|t| t == "--") {
        merged.extend(theirs[p..].iter().cloned());
    }
    let matches = SceneOnly::command().try_get_matches_from(&merged).map_err(one_line)?;
    let parsed = SceneOnly::from_arg_matches(&matches).map_err(one_line)?;
    Ok((parsed.scene, merged))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(args: &[&str]) -> ArgMatches {
        let all = crate::Cli::command().try_get_matches_from(["illume", "profile"].iter().chain(args)).unwrap();
        all.subcommand_matches("profile").unwrap().clone()
    }

    #[test]
    fn a_side_overrides_only_what_it_names() {
        let m = profile(&["scene.gltf", "--width", "320", "--no-culling", "--frames", "9", "--shading", "flat"]);
        let (a, tokens) = side("A", "--shading gouraud --height 100", &m).unwrap();
        assert_eq!((a.render.width, a.render.height), (320, 100));
        assert_eq!(a.render.shading, crate::cli::ShadingArg::All(illume::options::ShadingMethod::Gouraud));
        assert!(a.render.no_culling);
        assert_eq!(a.scene.as_deref(), Some(std::path::Path::new("scene.gltf")));
        assert!(!tokens.iter().any(|t| t == "--frames=9"), "only scene flags: {tokens:?}");
        let (b, _) = side("B", "other.glb", &m).unwrap();
        assert_eq!(b.scene.as_deref(), Some(std::path::Path::new("other.glb")));
        assert_eq!(b.render.shading, crate::cli::ShadingArg::All(illume::options::ShadingMethod::Flat));
    }

    #[test]
    fn a_bad_side_is_one_line_naming_it() {
        let m = profile(&[]);
        let e = side("B", "--shadng phong", &m).unwrap_err().to_string();
        assert!(e.starts_with("--compare B") && e.contains("--shadng") && !e.contains('\n'), "{e}");
        assert!(side("A", "--width 'unclosed", &m).unwrap_err().to_string().contains("quotes"));
        assert!(side("A", "--width wide", &m).unwrap_err().to_string().contains("wide"));
    }

    #[test]
    fn tokens_round_trip() {
        let m = profile(&["--width=64", "--validation", "--", "-odd name.gltf"]);
        let t = scene_tokens(&m);
        assert_eq!(t, ["--width=64", "--", "-odd name.gltf"].map(OsString::from));
    }
}
