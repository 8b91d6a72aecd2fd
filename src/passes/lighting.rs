//! Lighting pass (glsl/lighting.comp): the lighting equation per pixel over the G-buffer, into the
//! linear HDR lit image. One compute invocation per pixel of the lit rectangle, in strips — or, with
//! tiled culling, one 16×16 workgroup per tile, each looping over its tile's lights only.
//!
//! [`LightingPlan`] makes the choices the frame's other passes depend on (the light loop, the lit
//! rectangle, the tile lists' size); [`LightingPass`] records the dispatch.

use super::plan::{FrameConstants, FrameInputs, MeshPlan};
use super::Pass;
use super::{lit_rect, needs, tile_culling};
use crate::camera::View;
use crate::error::Result;
use crate::gpu::features::lighting_constants;
use crate::gpu::interface::{
    culling, variant_name, RECT_ORIGIN_SHIFT, TILE, UNIFORM_LIGHTS, UNIFORM_MATERIALS, UNROLLED_MAX_LIGHTS,
};
use crate::gpu::reflection::{lighting_comp as b, spec, variant, SpecId};
use crate::gpu::LightingParams;
use crate::options::{Culling, RenderOptions, ShadingMethod};
use crate::resources::GpuScene;
use crate::vulkan::pipeline::{DispatchPiece, Pipeline};
use crate::vulkan::{Access, Device, DeviceInfo, Use};
use ash::vk;
use std::sync::Arc;

/// Where the lighting pass reads each pixel's material: the MATERIALS_UNIFORM constant.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum MaterialFetch {
    /// From the uniform buffer view of the first [`UNIFORM_MATERIALS`] materials: on lavapipe a
    /// gather per word instead of a lane-by-lane, branching storage-buffer load (docs/performance.md).
    Uniform,
    /// From the storage buffer: any number of materials.
    Storage,
}

impl MaterialFetch {
    /// Uniform when the scene's materials fit and the pipeline may be specialised to it.
    pub fn choose(material_count: usize, uniform_allowed: bool) -> Self {
        if uniform_allowed && material_count <= UNIFORM_MATERIALS as usize {
            MaterialFetch::Uniform
        } else {
            MaterialFetch::Storage
        }
    }
}

/// Where the lighting pass's loops read the lights: the LIGHTS_UNIFORM constant. (The unrolled loop
/// always reads the uniform buffer.)
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum LightFetch {
    /// From the uniform buffer view of the first [`UNIFORM_LIGHTS`] lights: on lavapipe a gather per
    /// word instead of a lane-by-lane, branching storage-buffer load (docs/performance.md).
    Uniform,
    /// From the storage buffer: any number of lights.
    Storage,
}

impl LightFetch {
    /// Uniform when the frame's lights fit and the pipeline may be specialised to it.
    pub fn choose(light_count: u32, uniform_allowed: bool) -> Self {
        if uniform_allowed && light_count <= UNIFORM_LIGHTS {
            LightFetch::Uniform
        } else {
            LightFetch::Storage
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

/// How the lighting pass loops over the lights: specialisation constants of its pipeline.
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
        // Up to CULL_MIN_LIGHTS unrolling beats culling; above it only a frame without culling unrolls.
        let unrolled = light_count <= CULL_MIN_LIGHTS || culling == Culling::Off;
        if unroll && unrolled && (1..=UNROLLED_MAX_LIGHTS).contains(&light_count) {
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
    ///
    /// A device of fewer than 256 invocations per workgroup (Vulkan guarantees 128) gets narrower
    /// strips and a tile in several workgroups of fewer rows (passes/needs.rs): each pixel's
    /// arithmetic is the same, and so is the image.
    pub fn workgroup(self, rect_width: u32, device: &DeviceInfo) -> (u32, u32) {
        let invocations = device.max_compute_workgroup_invocations;
        if matches!(self, LightLoop::Tiled | LightLoop::TiledShared) {
            return (TILE, needs::tile_rows(invocations));
        }
        let fits = invocations >= WIDE_STRIP * STRIP_ROWS && device.max_compute_workgroup_size_x >= WIDE_STRIP;
        let waste = rect_width.div_ceil(WIDE_STRIP) * WIDE_STRIP - rect_width;
        if fits && waste * 8 <= rect_width {
            (WIDE_STRIP, STRIP_ROWS)
        } else {
            (needs::narrow_strip(invocations), STRIP_ROWS)
        }
    }

    /// Its specialisation constants, with the workgroup size.
    fn spec_constants(self, (x, y): (u32, u32)) -> [(SpecId, u32); 7] {
        let [d, p, s, e] = if let LightLoop::Unrolled(k) = self { k } else { [0; 4] };
        let culling = match self {
            LightLoop::Tiled => culling::TILE_PASS,
            LightLoop::TiledShared => culling::IN_PASS,
            LightLoop::Unrolled(_) | LightLoop::All => culling::NONE,
        };
        [
            (spec::CULLING, culling),
            (spec::UNROLLED_LIGHTS, d + p + s + e),
            (spec::WORKGROUP_SIZE_X, x),
            (spec::WORKGROUP_SIZE_Y, y),
            (spec::UNROLLED_DIRECTIONAL, d),
            (spec::UNROLLED_POINT, p),
            (spec::UNROLLED_SMOOTH_SPOT, s),
        ]
    }
}

/// The deferred half's choices for one frame.
#[derive(Clone, Debug)]
pub struct LightingPlan {
    pub light_loop: LightLoop,
    pub fetch: MaterialFetch,
    pub light_fetch: LightFetch,
    /// The pixels [x0, x1) × [y0, y1) the pass runs over (x0, y0 multiples of the tile).
    pub rect: [u32; 4],
    pub workgroup: (u32, u32),
    /// Tiles per row and column of the rectangle.
    pub tiles: (u32, u32),
    /// Entries per tile list (0 without the tile culling pass).
    pub capacity: u32,
    pub params: LightingParams,
}

impl LightingPlan {
    /// None when the frame has no deferred half.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &DeviceInfo,
        scene: &GpuScene,
        view: &View,
        options: &RenderOptions,
        meshes: &MeshPlan,
        light_kinds: [u32; 4],
        constants: &FrameConstants,
    ) -> Option<Self> {
        if !meshes.deferred() {
            return None;
        }
        let light_loop = LightLoop::choose(light_kinds, options.culling, options.specialization.unrolled_lights);
        // Only the pixels the Phong meshes can cover need the pass (lit_rect.rs).
        let rect = if options.specialization.lit_rect {
            let boxes: Vec<_> = scene
                .bounds
                .iter()
                .zip(&meshes.methods)
                .filter(|(_, m)| **m == ShadingMethod::Phong)
                .filter_map(|(b, _)| *b)
                .collect();
            lit_rect::covered_rect(&boxes, view, TILE)
        } else {
            [0, 0, view.width, view.height]
        };
        let tiled = light_loop == LightLoop::Tiled;
        let tiles = tile_culling::tiles(rect);
        let [d, p, s, e] = light_kinds;
        let capacity =
            if tiled { tile_culling::list_capacity(p + s + e, tiles.0 * tiles.1, device.max_storage_buffer_range) } else { 0 };
        let projection = constants.camera.projection;
        let params = LightingParams {
            ambient: constants.ambient,
            background: constants.background,
            size: [view.width, view.height, tiles.0, rect_origin(rect)],
            counts: [d, p, s + e, capacity],
            right: constants.camera.right,
            up: constants.camera.up,
            back: constants.camera.back,
            projection: [projection[0], projection[1], projection[2]],
            first_group: 0,
        };
        Some(LightingPlan {
            light_loop,
            fetch: MaterialFetch::choose(scene.material_count, options.specialization.uniform_materials),
            light_fetch: LightFetch::choose(light_kinds.iter().sum(), options.specialization.uniform_lights),
            rect,
            workgroup: light_loop.workgroup(rect[2] - rect[0], device),
            tiles,
            capacity,
            params,
        })
    }

    /// Bytes of the tile lists (one word is bound when the frame has no tile culling pass: the
    /// pipeline declares the binding either way).
    pub fn tile_list_bytes(&self) -> u64 {
        if self.light_loop == LightLoop::Tiled {
            tile_culling::list_bytes(self.tiles.0 * self.tiles.1, self.capacity)
        } else {
            4
        }
    }
}

/// The push-constant word holding the rectangle's origin.
pub fn rect_origin(rect: [u32; 4]) -> u32 {
    rect[0] | rect[1] << RECT_ORIGIN_SHIFT
}

/// `params` for one piece of a dispatch: with its first workgroup, x | y << RECT_ORIGIN_SHIFT
/// (`first_group` in glsl/lighting_params.glsl). The lighting and tile culling grids are at most
/// 16384 / 16 × 16384 / 4 workgroups (MAX_SIDE), so each offset fits its 16 bits.
pub fn piece_params(params: &LightingParams, piece: &DispatchPiece) -> LightingParams {
    let [x, y] = piece.first;
    assert!(x < 1 << RECT_ORIGIN_SHIFT && y < 1 << RECT_ORIGIN_SHIFT, "workgroup offset {x}, {y} past 16 bits");
    LightingParams { first_group: x | y << RECT_ORIGIN_SHIFT, ..*params }
}

pub struct LightingPass<'f> {
    f: &'f FrameInputs<'f>,
    plan: &'f LightingPlan,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
    /// The lit rectangle's grid, in dispatches within maxComputeWorkGroupCount.
    pieces: Vec<DispatchPiece>,
}

impl<'f> LightingPass<'f> {
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        let Some(plan) = f.lighting else { return Ok(None) };
        let (specular, layout) = (f.options.specular, f.layout);
        if plan.light_loop == LightLoop::TiledShared {
            f.device.capabilities.require("in-pass culling", needs::IN_PASS_CULLING)?;
        }
        let [p, n] = layout.axes();
        let shader = variant(&variant_name("lighting.comp", &[p, n, ('g', f.choices.subgroups.code()), f.material_inputs()]))?;
        let mut constants = lighting_constants(specular, f.features);
        constants.extend(plan.light_loop.spec_constants(plan.workgroup));
        constants.push((spec::MATERIALS_UNIFORM, (plan.fetch == MaterialFetch::Uniform) as u32));
        constants.push((spec::LIGHTS_UNIFORM, (plan.light_fetch == LightFetch::Uniform) as u32));
        let (wx, wy) = plan.workgroup;
        let name = format!(
            "lighting {layout:?} {specular:?} {:?} {:?} {:?} {:?} {wx}x{wy} {:?}{}",
            f.features,
            plan.light_loop,
            plan.fetch,
            plan.light_fetch,
            f.choices.subgroups,
            f.material_inputs_label()
        );
        let pipeline = f.pipelines.get(name, |cache, name| Pipeline::compute(f.device, cache, shader, &constants, name))?;
        let (t, lights, materials) = (f.targets, f.buffers.lights(), &f.scene.materials);
        let set = f
            .descriptors
            .set(&pipeline)
            .storage_image(b::G_POSITION, &t.position)
            .storage_image(b::G_NORMAL, &t.normal)
            .storage_image(b::G_MATERIAL, &t.material)
            .storage_image(b::OUT_COLOR, &t.output)
            .storage_buffer(b::LIGHTS, lights)
            .uniform_buffer(b::FEW_LIGHTS, lights)
            .storage_buffer(b::MATERIALS, materials)
            .uniform_buffer(b::FEW_MATERIALS, materials)
            .storage_buffer(b::TILE_LISTS, f.buffers.tile_lists());
        let set = match f.material_targets {
            Some(m) => set.sampled_image(b::G_TINT, &m.tint).sampled_image(b::G_GLOW, &m.glow),
            None => set,
        }
        .write("lighting set")?;
        let r = plan.rect;
        let pieces = pipeline.pieces([r[2].saturating_sub(r[0]), r[3].saturating_sub(r[1])]);
        Ok(Some(LightingPass { f, plan, pipeline, set, pieces }))
    }
}

impl Pass for LightingPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("lighting")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let t = self.f.targets;
        // The material inputs, like the rest of the G-buffer, must have landed.
        let inputs = self.f.material_targets.into_iter().flat_map(|m| [&m.tint, &m.glow]);
        let inputs = inputs.map(|image| Use::image(image, Access::ComputeShaderRead));
        let mut uses = vec![
            // The G-buffer pass's attachment writes must have landed; storage images are read in GENERAL.
            Use::image(&t.position, Access::ComputeShaderRead),
            Use::image(&t.normal, Access::ComputeShaderRead),
            Use::image(&t.material, Access::ComputeShaderRead),
            // Written as a storage image; outside the rectangle the background clear came first.
            Use::image(&t.output, Access::ComputeShaderWrite),
            // Written by the tile culling pass (if the frame has it): its writes must be visible.
            Use::buffer(self.f.buffers.tile_lists().buffer, Access::ComputeShaderRead),
            Use::buffer(self.f.buffers.lights(), Access::ComputeShaderRead),
            Use::buffer(&self.f.scene.materials, Access::ComputeShaderRead),
        ];
        uses.extend(inputs);
        uses
    }

    fn record(&self, _device: &Device, cmd: vk::CommandBuffer) {
        self.pipeline.bind(cmd, self.set);
        for piece in &self.pieces {
            self.pipeline.push(cmd, &piece_params(&self.plan.params, piece));
            // Each piece is within the limit (Pipeline::pieces): a refusal is a bug.
            self.pipeline.dispatch(cmd, piece.groups).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
