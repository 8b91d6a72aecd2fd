//! The SPIR-V that build.rs compiled from glsl/, embedded in the binary.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// The SPIR-V of `name` (e.g. "gbuffer.vert", "lighting.comp.p0n0").
pub fn spirv(name: &str) -> crate::error::Result<&'static [u8]> {
    SPIRV
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, code)| *code)
        .ok_or_else(|| crate::error::Error::Vulkan(format!("no embedded shader named {name}")))
}
