//! The f64 CPU reference: the lighting equation (lighting.rs, a term-for-term mirror of
//! glsl/lighting.glsl) and a ray caster over analytic surfaces (truth.rs) that gives the exact
//! per-pixel answer against which every GPU image is measured.

pub mod lighting;
pub mod truth;

pub use truth::{render_truth, Surface, TruthImage};
