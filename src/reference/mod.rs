//! The f64 CPU reference: the lighting equation (lighting.rs, a term-for-term mirror of
//! glsl/lighting.glsl) and a ray caster over analytic surfaces (truth.rs) that gives the exact
//! per-pixel answer against which every GPU image is measured, with the material inputs (material.rs)
//! read from textures sampled as Vulkan specifies (texture.rs).

pub mod lighting;
pub mod material;
pub mod texture;
pub mod truth;

pub use truth::{render_truth, sphere_color, Surface, TruthImage};
