//! The one place Rust and GLSL meet.
//!
//! - [`interface`]: the numbers both sides use (tile size, light codes, material-word bits, ...),
//!   defined once; build.rs writes them into the GLSL header `interface.glsl`.
//! - [`reflection`]: what the GLSL declares (bindings, push constants, specialisation ids, vertex
//!   inputs, struct layouts), reflected from the SPIR-V by build.rs, with the embedded SPIR-V.
//! - [`types`]: the Rust mirrors of the structs the shaders read, checked against the reflection.
//! - [`lights`], [`features`]: the per-frame light data and the specialisation to a scene.

pub mod features;
pub mod interface;
pub mod lights;
pub mod reflection;
pub mod types;

pub use features::SceneFeatures;
pub use types::{
    CameraParams, CompositeParams, GBufferParams, GpuLight, GpuMaterial, GpuMaterialInputs, GpuTextureSlot, LightingParams,
    RasterParams, SurfaceParams,
};
