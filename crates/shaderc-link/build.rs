//! Finds the library folder shaderc-sys will search (the same order: SHADERC_LIB_DIR, $VULKAN_SDK/lib,
//! the system's), and when its libshaderc_combined.a lacks glslang, links glslang and SPIRV-Tools
//! from the same folder. See src/lib.rs.

use std::path::{Path, PathBuf};

/// glslang (glslang-dev) and SPIRV-Tools (spirv-tools), in dependency order.
const LIBRARIES: &[&str] = &[
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "SPIRV",
    "HLSL",
    "OGLCompiler",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

fn search_dir() -> Option<PathBuf> {
    if let Ok(dir) = std::env::var("SHADERC_LIB_DIR") {
        return Some(dir.into());
    }
    if let Ok(sdk) = std::env::var("VULKAN_SDK") {
        return Some(Path::new(&sdk).join("lib"));
    }
    if std::env::var("CARGO_CFG_TARGET_OS").ok()? != "linux" {
        return None;
    }
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").ok()?;
    let arch = if arch == "x86" { "i386".to_string() } else { arch };
    [format!("/usr/lib/{arch}-linux-gnu"), "/usr/lib64".into(), "/usr/lib".into()]
        .into_iter()
        .map(PathBuf::from)
        .find(|p| p.is_dir())
}

/// Whether the archive holds glslang's objects itself (a Vulkan SDK's or a source build's does).
fn has_glslang(archive: &Path) -> bool {
    let Ok(file) = std::fs::File::open(archive) else { return false };
    let mut archive = ar::Archive::new(file);
    while let Some(Ok(entry)) = archive.next_entry() {
        let name = String::from_utf8_lossy(entry.header().identifier()).to_lowercase();
        if name.starts_with("shaderlang") || name.starts_with("glslang_c_interface") {
            return true;
        }
    }
    false
}

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    println!("cargo:rerun-if-env-changed=VULKAN_SDK");
    let dir = search_dir();
    let combined = dir.as_ref().map(|d| d.join("libshaderc_combined.a")).filter(|p| p.is_file());
    let path = match (&dir, &combined) {
        (Some(dir), Some(combined)) => {
            println!("cargo:rerun-if-changed={}", combined.display());
            if has_glslang(combined) {
                format!("the system's shaderc ({}), which carries glslang", combined.display())
            } else {
                let missing: Vec<&str> = LIBRARIES.iter().copied().filter(|l| !dir.join(format!("lib{l}.a")).is_file()).collect();
                if !missing.is_empty() {
                    eprintln!(
                        "error: {} holds shaderc without glslang, and lib{}.a {} missing from {}; install glslang-dev and spirv-tools (scripts/setup.sh does), or remove libshaderc-dev to build glslang from source",
                        combined.display(),
                        missing.join(".a, lib"),
                        if missing.len() == 1 { "is" } else { "are" },
                        dir.display()
                    );
                    std::process::exit(1);
                }
                println!("cargo:rustc-link-search=native={}", dir.display());
                for l in LIBRARIES {
                    println!("cargo:rustc-link-lib=static:+whole-archive={l}");
                }
                format!("the system's shaderc with glslang and SPIRV-Tools from {}", dir.display())
            }
        }
        _ => "glslang and SPIRV-Tools built from source by shaderc-sys (no system libshaderc_combined.a; scripts/setup.sh installs one)".to_string(),
    };
    println!("cargo:warning=shaderc: {path}");
    println!("cargo:rustc-env=ILLUME_SHADERC_PATH={path}");
}
