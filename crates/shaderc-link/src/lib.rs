//! Makes the `shaderc` crate link against the system's shaderc when one is installed.
//!
//! Without its `build-from-source` feature, `shaderc-sys` links `libshaderc_combined.a` from the
//! system library folder when it finds one, and otherwise builds glslang and SPIRV-Tools from
//! source (about 7 minutes on 2 cores). Debian's and Ubuntu's `libshaderc-dev` ship a
//! `libshaderc_combined.a` that holds shaderc alone, without the glslang and SPIRV-Tools it calls,
//! so linking it alone fails. This crate's build script adds the static libraries of `glslang-dev`
//! and `spirv-tools` (whole archives, so their order on the link line does not matter).
//!
//! illume's build.rs calls [`path_taken`] so that this crate, and with it those libraries, is
//! linked into the build script, and prints the answer.

/// Which way shaderc was found, in a sentence.
pub fn path_taken() -> &'static str {
    env!("ILLUME_SHADERC_PATH")
}
