//! What every pass of one frame reads: the frame's plan (which meshes each method shades), its
//! constants, and the resources to bind.

use super::lighting::LightingPlan;
use super::needs::DeviceChoices;
use crate::camera::View;
use crate::error::{Error, Result};
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu::types::v4;
use crate::gpu::{CameraParams, SceneFeatures};
use crate::options::{RenderOptions, ShadingMethod};
use crate::resources::{FrameBuffers, FrameTargets, GpuScene, MaterialTargets};
use crate::scene::{MeshRange, Scene};
use crate::vulkan::{DescriptorPool, Device, Pipelines};
use std::sync::Arc;

/// Which meshes each shading method draws: one concrete method per mesh. Meshes with an
/// alpha-blended material are drawn forward, blended over everything opaque (`blended`), whatever
/// method was asked for.
pub struct MeshPlan {
    /// Each mesh's method, in [`Scene::meshes`] order (forward for blended meshes).
    pub methods: Vec<ShadingMethod>,
    /// Whether each mesh is blended.
    pub blend: Vec<bool>,
    pub flat: Vec<MeshRange>,
    pub gouraud: Vec<MeshRange>,
    pub phong: Vec<MeshRange>,
    pub forward: Vec<MeshRange>,
    pub blended: Vec<MeshRange>,
}

impl MeshPlan {
    /// `blend`: whether each mesh's material is alpha-blended.
    pub fn new(meshes: &[MeshRange], methods: &[ShadingMethod], blend: &[bool]) -> Result<Self> {
        if methods.len() != meshes.len() || blend.len() != meshes.len() {
            return Err(Error::Options(format!(
                "a shading plan needs one method per mesh ({} meshes, {} methods)",
                meshes.len(),
                methods.len()
            )));
        }
        let methods: Vec<ShadingMethod> =
            methods.iter().zip(blend).map(|(&m, &b)| if b { ShadingMethod::Forward } else { m }).collect();
        let pick = |keep: &dyn Fn(usize) -> bool| (0..meshes.len()).filter(|&i| keep(i)).map(|i| meshes[i].clone()).collect();
        let of = |method| pick(&|i| methods[i] == method && !blend[i]);
        Ok(MeshPlan {
            flat: of(ShadingMethod::Flat),
            gouraud: of(ShadingMethod::Gouraud),
            phong: of(ShadingMethod::Phong),
            forward: of(ShadingMethod::Forward),
            blended: pick(&|i| blend[i]),
            methods,
            blend: blend.to_vec(),
        })
    }

    /// The meshes drawn with `method`.
    pub fn ranges(&self, method: ShadingMethod) -> &[MeshRange] {
        match method {
            ShadingMethod::Flat => &self.flat,
            ShadingMethod::Gouraud => &self.gouraud,
            ShadingMethod::Phong => &self.phong,
            ShadingMethod::Forward => &self.forward,
        }
    }

    /// The indices (in [`Scene::meshes`] order) of the opaque meshes drawn with `method`.
    pub fn indices(&self, method: ShadingMethod) -> impl Iterator<Item = usize> + '_ {
        (0..self.methods.len()).filter(move |&i| self.methods[i] == method && !self.blend[i])
    }

    /// The indices of the blended meshes.
    pub fn blended_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.blend.len()).filter(|&i| self.blend[i])
    }

    /// Whether the colour raster pass draws anything (flat, Gouraud, forward or blended meshes).
    pub fn rastered(&self) -> bool {
        !(self.flat.is_empty() && self.gouraud.is_empty() && self.forward.is_empty() && self.blended.is_empty())
    }

    /// Whether the deferred half runs: Phong meshes, or nothing at all to draw (then the lighting
    /// pass fills the image with the background).
    pub fn deferred(&self) -> bool {
        !self.phong.is_empty() || !self.rastered()
    }
}

/// The values several passes push: the camera and the scene's constant colours, in f32.
pub struct FrameConstants {
    /// World → camera rotation × projection (positions are made camera-relative in the shaders).
    pub view_proj: [f32; 16],
    pub eye: [f32; 4],
    /// The camera's unit viewing direction (depth-only positions).
    pub forward: [f32; 4],
    /// The camera's axes and projection (rebuilding positions from depth).
    pub camera: CameraParams,
    pub ambient: [f32; 4],
    pub background: [f32; 4],
}

impl FrameConstants {
    pub fn new(scene: &Scene, view: &View) -> Self {
        // The view matrix without translation: the shaders subtract the eye themselves.
        let mut rotation = view.world_to_camera();
        rotation.w_axis = glam::DVec4::W;
        FrameConstants {
            view_proj: (view.projection_matrix() * rotation).as_mat4().to_cols_array(),
            eye: v4(view.eye(), 0.0),
            forward: v4(-view.camera_to_world.z_axis.truncate().normalize(), 0.0),
            camera: CameraParams::new(view),
            ambient: v4(scene.ambient, 0.0),
            background: v4(scene.background, 1.0),
        }
    }

    /// The colour the lighting pass writes where there is no geometry: the background, clamped as
    /// sanitize() in lighting.glsl clamps it, alpha 1.
    pub fn background_texel(&self) -> [f32; 4] {
        let b = |c: f32| if c.is_nan() { 0.0 } else { c.clamp(0.0, f32::MAX) };
        [b(self.background[0]), b(self.background[1]), b(self.background[2]), 1.0]
    }
}

/// Everything the passes of one frame read.
pub struct FrameInputs<'a> {
    pub device: &'a Arc<Device>,
    pub pipelines: &'a Pipelines,
    pub descriptors: &'a DescriptorPool,
    pub scene: &'a GpuScene,
    pub targets: &'a FrameTargets,
    /// The G-buffer layout the frame uses: the options' unless the device made it fall back
    /// (passes/needs.rs).
    pub layout: GBufferLayout,
    /// What the device made the context choose (depth format, shader variants, timing).
    pub choices: &'a DeviceChoices,
    pub buffers: &'a FrameBuffers,
    pub view: &'a View,
    pub options: &'a RenderOptions,
    pub meshes: &'a MeshPlan,
    pub constants: &'a FrameConstants,
    /// What the pipelines are specialised to (every feature when specialisation is off).
    pub features: SceneFeatures,
    /// Directional, point, smooth-spot and exponent-spot lights: the light buffer holds them in
    /// that order (padded after them).
    pub light_kinds: [u32; 4],
    /// The deferred half's setup, when there is one.
    pub lighting: Option<&'a LightingPlan>,
    /// The G-buffer's tint and glow images, for a scene with surface inputs and a deferred half.
    pub material_targets: Option<&'a MaterialTargets>,
}

impl FrameInputs<'_> {
    /// The MATERIAL_INPUTS axis of the shader variants this frame draws with: ON exactly when the
    /// scene has surface inputs (textures, vertex colours, masks).
    pub fn material_inputs(&self) -> (char, u32) {
        use crate::gpu::interface::material_inputs::{OFF, ON};
        ('t', if self.scene.surface.is_some() { ON } else { OFF })
    }

    /// The MATERIAL_INPUTS axis in a pipeline's name (its cache key): pipelines of the two variants
    /// must not be taken for each other.
    pub fn material_inputs_label(&self) -> &'static str {
        if self.scene.surface.is_some() {
            " with material inputs"
        } else {
            ""
        }
    }

    pub fn light_count(&self) -> u32 {
        self.light_kinds.iter().sum()
    }
}
