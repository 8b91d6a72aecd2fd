//! `illume inspect SCENE`: what a glTF scene holds and what illume will do with it, as text or
//! `--json`. Needs no Vulkan device.

use super::scene_args::{byte_size, load_options, BudgetArgs};
use anyhow::Context as _;
use illume::scene::inspect::{inspect, Inspection};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// glTF 2.0 scene (.gltf or .glb)
    scene: PathBuf,
    /// Print JSON instead of text
    #[arg(long)]
    json: bool,
    /// Let buffer and image URIs name files outside the scene's folder
    #[arg(long)]
    allow_outside_paths: bool,
    /// Largest scene file and buffer read, in bytes (suffixes K, M, G: powers of 1024)
    #[arg(long, value_parser = byte_size, default_value = "2G")]
    max_file_size: u64,
    /// Load as `render --strict` would (an unusable texture image makes the render verdict an error)
    #[arg(long)]
    strict: bool,
    #[command(flatten)]
    budgets: BudgetArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let i = inspect(&a.scene, &load_options(a.allow_outside_paths, a.max_file_size, a.strict, a.budgets))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&i).context("serialising the inspection")?);
    } else {
        print!("{}", text(&i));
    }
    Ok(())
}

/// `name` as " 'name'", or nothing.
fn named(name: &Option<String>) -> String {
    name.as_deref().map(|n| format!(" '{}'", illume::scene::printable(n))).unwrap_or_default()
}

/// A header line and the items below it, or "header: none".
fn section(out: &mut String, header: &str, items: &[String]) {
    if items.is_empty() {
        let _ = writeln!(out, "{header}: none");
    } else {
        let _ = writeln!(out, "{header}: {}", items.len());
        for item in items {
            let _ = writeln!(out, "  {item}");
        }
    }
}

fn text(i: &Inspection) -> String {
    let mut out = String::new();
    if let Some(g) = &i.generator {
        let _ = writeln!(out, "generator: {}", illume::scene::printable(g));
    }
    match &i.scene {
        Some(s) => _ = writeln!(out, "scene: {}{} (of {})", s.index, named(&s.name), i.scenes),
        None => _ = writeln!(out, "scene: none"),
    }
    match &i.render.error {
        None => _ = writeln!(out, "render: loads, {} triangles, {} vertices", i.render.triangles, i.render.vertices),
        Some(e) => _ = writeln!(out, "render: refused: {e}"),
    }
    let meshes: Vec<String> = i
        .meshes
        .iter()
        .map(|m| {
            format!(
                "mesh {}{}: {} primitive{}, {} triangles, drawn {} time{}",
                m.index,
                named(&m.name),
                m.primitives,
                if m.primitives == 1 { "" } else { "s" },
                m.triangles,
                m.instances,
                if m.instances == 1 { "" } else { "s" }
            )
        })
        .collect();
    section(&mut out, "meshes", &meshes);
    let materials: Vec<String> = i
        .materials
        .iter()
        .map(|m| format!("material {}{}: uses {}; ignores {}", m.index, named(&m.name), m.used.join(", "), m.ignored.join(", ")))
        .collect();
    section(&mut out, "materials", &materials);
    let textures: Vec<String> =
        i.textures.iter().map(|t| format!("texture {}{}: {}, {}", t.index, named(&t.name), t.status.name(), t.detail)).collect();
    section(&mut out, "textures", &textures);
    let lights: Vec<String> =
        i.lights.iter().map(|l| format!("light {}{}: {}, on {} node(s)", l.index, named(&l.name), l.kind, l.instances)).collect();
    section(&mut out, "lights", &lights);
    if i.lighting != "scene" {
        let _ = writeln!(out, "lighting: {}", i.lighting);
    }
    let cameras: Vec<String> = i.cameras.iter().map(|c| format!("camera {}{}: {}", c.index, named(&c.name), c.kind)).collect();
    section(&mut out, "cameras", &cameras);
    let animations: Vec<String> = i
        .animations
        .iter()
        .map(|a| {
            let d = a.duration.map_or("unknown duration".to_owned(), |d| format!("{d} s"));
            format!("animation {}{}: {} channels, {d}", a.index, named(&a.name), a.channels)
        })
        .collect();
    section(&mut out, "animations", &animations);
    let ignored: Vec<String> = i.ignored.iter().map(|x| format!("{}: {}", x.feature, x.instead)).collect();
    section(&mut out, "ignored", &ignored);
    section(&mut out, "warnings", &i.warnings);
    out
}
