//! Lighting pass (glsl/lighting.comp): one compute invocation per pixel; with culling one 16×16
//! workgroup per tile that culls the light list first; reads the G-buffer, writes the linear HDR image.

use crate::error::Result;
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu_types::{LightingParams, SceneFeatures};
use crate::options::{Culling, SpecularModel};
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::{Device, DeviceInfo};
use ash::vk;
use std::sync::Arc;

/// The tile size of lighting.comp (TILE): with culling, one workgroup per 16×16 tile.
pub const TILE: u32 = 16;

/// UNROLLED_MAX_LIGHTS of lighting.comp: the most lights the unrolled loop takes.
pub const UNROLLED_MAX_LIGHTS: u32 = 8;

/// UNIFORM_MATERIALS of lighting.comp: a scene with at most this many materials has the lighting
/// pass read them from a uniform buffer ([`MaterialFetch::Uniform`]).
pub const UNIFORM_MATERIALS: u32 = 256;

/// The bytes of that uniform buffer's view of the materials (FewMaterials): UNIFORM_MATERIALS
/// 48-byte materials, 12 KiB, under the 16 KiB maxUniformBufferRange every Vulkan device offers.
pub const UNIFORM_MATERIAL_BYTES: vk::DeviceSize =
    UNIFORM_MATERIALS as vk::DeviceSize * std::mem::size_of::<crate::gpu_types::GpuMaterial>() as vk::DeviceSize;

/// Where the lighting pass reads each pixel's material: specialisation constant 15 (MATERIALS_UNIFORM).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum MaterialFetch {
    /// From the uniform buffer view of the first [`UNIFORM_MATERIALS`] materials: on lavapipe a
    /// gather per word instead of a lane-by-lane, branching storage-buffer load (docs/performance.md).
    Uniform,
    /// From the storage buffer: any number of materials.
    Storage,
}

impl MaterialFetch {
    /// Uniform when the scene's materials fit and the pipeline may be specialised to the scene
    /// (`--no-specialize` keeps one general pipeline).
    pub fn choose(material_count: usize, uniform_allowed: bool) -> Self {
        if uniform_allowed && material_count <= UNIFORM_MATERIALS as usize {
            MaterialFetch::Uniform
        } else {
            MaterialFetch::Storage
        }
    }
}

/// The strips of the lighting pass without tiles: [`STRIP_ROWS`] rows, [`WIDE_STRIP`] or
/// [`NARROW_STRIP`] pixels wide (see [`LightLoop::workgroup`]).
pub const WIDE_STRIP: u32 = 256;
pub const NARROW_STRIP: u32 = 64;
pub const STRIP_ROWS: u32 = 4;

/// At or below this many lights tiled culling costs more than it saves (measured on lavapipe with
/// `illume bench perf --lights 4,8,16`: culled and brute force cross near 8).
pub const CULL_MIN_LIGHTS: u32 = 8;

/// How the lighting pass loops over the lights: a specialisation constant of its pipeline.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum LightLoop {
    /// Exactly this many directional, point, smooth-spot and exponent-spot lights, in that order (1
    /// to [`UNROLLED_MAX_LIGHTS`] in all): unrolled, each light's kind known, read from a uniform buffer.
    Unrolled([u32; 4]),
    /// Every light for every pixel; the count is a push constant.
    All,
    /// Tiled culling: each 16×16 tile loops over the lights that can reach it, listed by the tile
    /// culling pass (passes::tile_culling).
    Tiled,
    /// The same, with the lists built by the lighting pass's own workgroup in shared memory.
    TiledShared,
}

impl LightLoop {
    /// The loop for `kinds` = [directional, point, smooth spot, exponent spot] lights. `culling`
    /// allows tiled culling above [`CULL_MIN_LIGHTS`]; `unroll` allows a pipeline specialised to the
    /// light counts.
    pub fn choose(kinds: [u32; 4], culling: Culling, unroll: bool) -> Self {
        let light_count: u32 = kinds.iter().sum();
        if unroll && (1..=UNROLLED_MAX_LIGHTS).contains(&light_count) {
            return LightLoop::Unrolled(kinds);
        }
        match culling {
            Culling::TilePass if light_count > CULL_MIN_LIGHTS => LightLoop::Tiled,
            Culling::InPass if light_count > CULL_MIN_LIGHTS => LightLoop::TiledShared,
            _ => LightLoop::All,
        }
    }

    /// The workgroup size (x, y) over a lit rectangle `rect_width` pixels wide: a tile with tiled
    /// culling; else a strip of [`STRIP_ROWS`] rows, [`WIDE_STRIP`] pixels wide where the device
    /// allows it and the rectangle's last strip wastes at most an eighth of its width, else
    /// [`NARROW_STRIP`]. Why wide: llvmpipe pays a fixed cost per workgroup (it calls the shader
    /// once per workgroup, which then loops over its 8-wide batches); 4× fewer workgroups measured
    /// 0.86–0.94× the lighting time at 1 light (docs/performance.md, "Wide strips").
    pub fn workgroup(self, rect_width: u32, device: &DeviceInfo) -> (u32, u32) {
        if matches!(self, LightLoop::Tiled | LightLoop::TiledShared) {
            return (TILE, TILE);
        }
        let fits = device.max_compute_workgroup_invocations >= WIDE_STRIP * STRIP_ROWS
            && device.max_compute_workgroup_size_x >= WIDE_STRIP;
        let waste = rect_width.div_ceil(WIDE_STRIP) * WIDE_STRIP - rect_width;
        if fits && waste * 8 <= rect_width {
            (WIDE_STRIP, STRIP_ROWS)
        } else {
            (NARROW_STRIP, STRIP_ROWS)
        }
    }

    /// Specialisation constants 4 (CULLING: 0 none, 1 tile pass, 2 shared memory), 5 (UNROLLED_LIGHTS), 6 and 7 (workgroup size), 8 to 10
    /// (UNROLLED_DIRECTIONAL, UNROLLED_POINT, UNROLLED_SMOOTH_SPOT).
    fn spec_constants(self, (x, y): (u32, u32)) -> [(u32, u32); 7] {
        let [d, p, s, e] = if let LightLoop::Unrolled(k) = self { k } else { [0; 4] };
        let culling = match self {
            LightLoop::Tiled => 1,
            LightLoop::TiledShared => 2,
            _ => 0,
        };
        [(4, culling), (5, d + p + s + e), (6, x), (7, y), (8, d), (9, p), (10, s)]
    }
}

/// `workgroup` from [`LightLoop::workgroup`].
pub fn create_pipeline(
    device: &Arc<Device>,
    layout: GBufferLayout,
    specular: SpecularModel,
    features: SceneFeatures,
    lights: LightLoop,
    materials: MaterialFetch,
    workgroup: (u32, u32),
) -> Result<Pipeline> {
    let name = format!("lighting.comp.{}", layout.shader_suffix());
    let module = ShaderModule::new(device, spirv(&name)?, &name)?;
    use vk::DescriptorType as D;
    let c = vk::ShaderStageFlags::COMPUTE;
    // Bindings as declared in lighting.comp: position, normal, material word, output, lights,
    // materials, the first lights again as a uniform buffer (for the unrolled loop), the tile lists,
    // the first materials again as a uniform buffer (MaterialFetch::Uniform).
    let set = [
        binding(0, D::STORAGE_IMAGE, c),
        binding(1, D::STORAGE_IMAGE, c),
        binding(2, D::STORAGE_IMAGE, c),
        binding(3, D::STORAGE_IMAGE, c),
        binding(4, D::STORAGE_BUFFER, c),
        binding(5, D::STORAGE_BUFFER, c),
        binding(6, D::UNIFORM_BUFFER, c),
        binding(7, D::STORAGE_BUFFER, c),
        binding(8, D::UNIFORM_BUFFER, c),
    ];
    let push = vk::PushConstantRange { stage_flags: c, offset: 0, size: std::mem::size_of::<LightingParams>() as u32 };
    let shared = crate::gpu_types::spec_constants(specular, features);
    let fetch = (15, (materials == MaterialFetch::Uniform) as u32);
    let spec: Vec<(u32, u32)> = shared.iter().chain(lights.spec_constants(workgroup).iter()).chain([&fetch]).copied().collect();
    Pipeline::compute(
        device,
        &module,
        &set,
        push,
        &spec,
        &format!(
            "lighting pipeline {} {specular:?} {features:?} {lights:?} {materials:?} {}x{}",
            layout.shader_suffix(),
            workgroup.0,
            workgroup.1
        ),
    )
}

/// Records the pass over the pixels [x0, x1) × [y0, y1) of `rect` (x0, y0 multiples of the tile);
/// `params.size[3]` must hold x0 | y0 << 16 (see [`rect_origin`]).
/// `workgroup` is the pipeline's.
pub fn record(
    device: &Device,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    (wx, wy): (u32, u32),
    set: vk::DescriptorSet,
    params: &LightingParams,
    rect: [u32; 4],
) {
    let (w, h) = (rect[2].saturating_sub(rect[0]), rect[3].saturating_sub(rect[1]));
    // SAFETY: `cmd` is recording outside a render pass; handles live until the fence signals.
    unsafe {
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(params));
        device.raw.cmd_dispatch(cmd, w.div_ceil(wx), h.div_ceil(wy), 1);
    }
}

/// The push-constant word holding the rectangle's origin (x0 | y0 << 16; images are ≤ 16384 wide).
pub fn rect_origin(rect: [u32; 4]) -> u32 {
    rect[0] | rect[1] << 16
}
