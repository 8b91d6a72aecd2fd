//! Records one frame for a per-mesh plan of shading methods, in one command buffer:
//!
//! 1. surface lighting (compute): vertex colours for Gouraud meshes, triangle colours for flat ones;
//! 2. G-buffer pass (graphics) over the Phong meshes, then the lighting pass (compute) over the image;
//! 3. colour raster pass over the flat, Gouraud and forward meshes, into the lit image, depth-tested
//!    against the G-buffer pass's depth, so both halves of a mixed plan composite correctly;
//! 4. readback.
//!
//! A plan with one method skips the stages it does not need: all-Phong is classic deferred shading,
//! all-flat or all-Gouraud never touch the G-buffer.

use super::context::PipelineKey;
use super::frame::{record_readback, FrameInputs};
use super::gbuffer_readback::GBufferBuffers;
use super::Context;
use crate::error::{Error, Result};
use crate::gpu_types::{GBufferParams, LightingParams, RasterParams, SurfaceParams};
use crate::options::ShadingMethod;
use crate::passes;
use crate::passes::lighting::{LightLoop, MaterialFetch, UNIFORM_MATERIAL_BYTES, UNROLLED_MAX_LIGHTS};
use crate::scene::MeshRange;
use crate::vulkan::barrier::{self, ImageTransition};
use crate::vulkan::descriptors::{DescriptorPool, Resource};
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

/// The size of the lighting pass's uniform-buffer view of the first lights (FewLights).
const FEW_LIGHTS_BYTES: vk::DeviceSize =
    UNROLLED_MAX_LIGHTS as vk::DeviceSize * std::mem::size_of::<crate::gpu_types::GpuLight>() as vk::DeviceSize;

/// The meshes drawn with `method`.
fn ranges<'a>(meshes: &'a [MeshRange], plan: &'a [ShadingMethod], method: ShadingMethod) -> Vec<&'a MeshRange> {
    meshes.iter().zip(plan).filter(|(_, m)| **m == method).map(|(r, _)| r).collect()
}

impl Context {
    pub(crate) fn record_frame(
        &self,
        f: &FrameInputs,
        plan: &[ShadingMethod],
        timestamps: &mut TimestampPool,
    ) -> Result<Option<GBufferBuffers>> {
        let device = &self.device;
        let (options, targets, gpu) = (f.options, f.targets, f.gpu);
        let meshes = &gpu.meshes;
        if plan.len() != meshes.len() {
            return Err(Error::Options(format!(
                "a shading plan needs one concrete method per mesh ({} meshes, {} methods)",
                meshes.len(),
                plan.len()
            )));
        }
        let [flat, gouraud, phong, forward] =
            [ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Phong, ShadingMethod::Forward]
                .map(|m| ranges(meshes, plan, m));
        if !flat.is_empty() && !device.info.geometry_shader {
            return Err(Error::Vulkan(format!(
                "flat shading reads gl_PrimitiveID, which needs the geometryShader feature; {} lacks it",
                device.info.name
            )));
        }
        let rastered = !(flat.is_empty() && gouraud.is_empty() && forward.is_empty());
        let deferred = !phong.is_empty() || !rastered;

        // Colours per vertex (Gouraud) and per triangle (flat): front and back side, GPU-only.
        let vertex_colors = Buffer::new(
            device,
            if gouraud.is_empty() { 0 } else { gpu.vertex_count as u64 * 32 },
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuOnly,
            "vertex colours",
        )?;
        let triangle_colors = Buffer::new(
            device,
            if flat.is_empty() { 0 } else { gpu.index_count as u64 / 3 * 32 },
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuOnly,
            "triangle colours",
        )?;
        let pool = DescriptorPool::new(device, 8, "frame descriptors")?;
        let surface_set = |method, colors: &Buffer| -> Result<_> {
            let p = self.pipeline(PipelineKey::SurfaceLighting(method, options.specular, f.features))?;
            let set = pool.set(
                p.set_layout,
                &[
                    Resource::StorageBuffer(&gpu.vertices),
                    Resource::StorageBuffer(&gpu.indices),
                    Resource::StorageBuffer(&gpu.materials),
                    Resource::StorageBuffer(&f.lights),
                    Resource::StorageBuffer(colors),
                ],
                "surface lighting set",
            )?;
            Ok((p, set))
        };
        let raster_set = |method, colors: &Buffer| -> Result<_> {
            let p = self.pipeline(PipelineKey::RasterColor(method, options.specular, f.features))?;
            let set = pool.set(
                p.set_layout,
                &[Resource::StorageBuffer(colors), Resource::StorageBuffer(&gpu.materials), Resource::StorageBuffer(&f.lights)],
                "raster colour set",
            )?;
            Ok((p, set))
        };
        let vertex_lighting = if gouraud.is_empty() { None } else { Some(surface_set(ShadingMethod::Gouraud, &vertex_colors)?) };
        let triangle_lighting = if flat.is_empty() { None } else { Some(surface_set(ShadingMethod::Flat, &triangle_colors)?) };
        let mut raster = Vec::new();
        for (method, list, colors) in [
            (ShadingMethod::Flat, &flat, &triangle_colors),
            (ShadingMethod::Gouraud, &gouraud, &vertex_colors),
            (ShadingMethod::Forward, &forward, &f.lights),
        ] {
            if !list.is_empty() {
                raster.push((method, list, raster_set(method, colors)?));
            }
        }
        let full_rect = [0, 0, f.view.width, f.view.height];
        let deferred_pipelines = if deferred {
            let g = self.pipeline(PipelineKey::GBuffer(options.layout))?;
            let light_loop = LightLoop::choose(f.light_kinds, options.culling, options.specialization.unrolled_lights);
            // Only the pixels the Phong meshes can cover need the lighting pass (screen_rect.rs);
            // --no-specialize lights the whole image.
            let lit_rect = if options.specialization.lit_rect {
                let boxes: Vec<_> =
                    gpu.bounds.iter().zip(plan).filter(|(_, m)| **m == ShadingMethod::Phong).filter_map(|(b, _)| *b).collect();
                super::screen_rect::covered_rect(&boxes, f.view, passes::lighting::TILE)
            } else {
                full_rect
            };
            let fetch = MaterialFetch::choose(gpu.material_count, options.specialization.uniform_materials);
            let workgroup = light_loop.workgroup(lit_rect[2] - lit_rect[0], &device.info);
            let l =
                self.pipeline(PipelineKey::Lighting(options.layout, options.specular, f.features, light_loop, fetch, workgroup))?;
            let gset = pool.set(g.set_layout, &[Resource::StorageBuffer(&gpu.materials)], "gbuffer set")?;
            // The tile lists: written by the culling pass, read by the lighting pass, GPU-only. The
            // lighting pipeline declares them whether or not it reads them, so one word is bound then.
            let culling = light_loop == LightLoop::Tiled;
            let (tx, ty) = passes::tile_culling::tiles(lit_rect);
            let capacity =
                if culling { passes::tile_culling::list_capacity(f.light_count() - f.light_kinds[0], tx * ty) } else { 0 };
            let list_bytes = if culling { passes::tile_culling::list_bytes(tx * ty, capacity) } else { 4 };
            let tile_lists = Buffer::new(
                device,
                list_bytes,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "tile light lists",
            )?;
            let lset = pool.set(
                l.set_layout,
                &[
                    Resource::StorageImage(&targets.position),
                    Resource::StorageImage(&targets.normal),
                    Resource::StorageImage(&targets.material),
                    Resource::StorageImage(&targets.output),
                    Resource::StorageBuffer(&f.lights),
                    Resource::StorageBuffer(&gpu.materials),
                    Resource::UniformBuffer(&f.lights, FEW_LIGHTS_BYTES),
                    Resource::StorageBuffer(&tile_lists),
                    Resource::UniformBuffer(&gpu.materials, UNIFORM_MATERIAL_BYTES),
                ],
                "lighting set",
            )?;
            let cull = if culling {
                let c = self.pipeline(PipelineKey::TileCulling(options.layout, f.features))?;
                let set = pool.set(
                    c.set_layout,
                    &[
                        Resource::StorageImage(&targets.position),
                        Resource::StorageImage(&targets.material),
                        Resource::StorageBuffer(&f.lights),
                        Resource::StorageBuffer(&tile_lists),
                    ],
                    "tile culling set",
                )?;
                Some((c, set))
            } else {
                None
            };
            let [d, p, s, e] = f.light_kinds;
            let params = LightingParams {
                ambient: f.ambient,
                background: f.background,
                size: [f.view.width, f.view.height, tx, passes::lighting::rect_origin(lit_rect)],
                counts: [d, p, s + e, capacity],
                camera: f.camera,
            };
            Some((g, gset, l, lset, workgroup, lit_rect, cull, params, tile_lists))
        } else {
            None
        };
        let readback = if options.read_gbuffer && deferred { Some(GBufferBuffers::new(self, targets)?) } else { None };

        let undefined = (S::NONE, A::NONE, L::UNDEFINED);
        let attach = (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL);
        let depth_attach = (
            S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            L::DEPTH_ATTACHMENT_OPTIMAL,
        );
        let storage_read = (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL);
        let storage_write = (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL);

        self.commands.run("frame", |cmd| {
            timestamps.reset(cmd);
            // 1. Surface lighting, one dispatch per mesh over its vertices or triangles.
            for (name, lit, list, per_vertex) in
                [("vertex lighting", &vertex_lighting, &gouraud, true), ("triangle lighting", &triangle_lighting, &flat, false)]
            {
                let Some((p, set)) = lit else { continue };
                timestamps.begin(cmd, name);
                for r in list.iter() {
                    let (base, count) =
                        if per_vertex { (r.first_vertex, r.vertex_count) } else { (r.first_index / 3, r.index_count / 3) };
                    passes::surface_lighting::record(
                        device,
                        cmd,
                        p,
                        *set,
                        &SurfaceParams { eye: f.eye, ambient: f.ambient, counts: [count, f.light_count(), base, 0] },
                    );
                }
                timestamps.end(cmd);
            }
            if vertex_lighting.is_some() || triangle_lighting.is_some() {
                // Compute writes of the colours → vertex (Gouraud) or fragment (flat) shader reads.
                barrier::memory(
                    device,
                    cmd,
                    (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE),
                    (S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ),
                );
            }

            // 2. Deferred half: G-buffer images start UNDEFINED (the pass clears them).
            let mut output_state = undefined;
            if let Some((g, gset, l, lset, workgroup, lit_rect, cull, lighting_params, _tile_lists)) = &deferred_pipelines {
                let lit_rect = *lit_rect;
                let to_attach = |image| ImageTransition { image, from: undefined, to: attach };
                // The output image: cleared to the background outside the lighting pass's rectangle
                // (a clear is a transfer write; GENERAL serves both the clear and the storage writes).
                let output_from = if lit_rect == full_rect {
                    undefined
                } else {
                    let cleared = (S::CLEAR, A::TRANSFER_WRITE, L::GENERAL);
                    barrier::images(device, cmd, &[ImageTransition { image: &targets.output, from: undefined, to: cleared }]);
                    crate::vulkan::commands::clear_color_image(device, cmd, &targets.output, L::GENERAL, f.background_texel());
                    cleared
                };
                barrier::images(
                    device,
                    cmd,
                    &[
                        to_attach(&targets.position),
                        to_attach(&targets.normal),
                        to_attach(&targets.material),
                        ImageTransition { image: &targets.depth, from: undefined, to: depth_attach },
                    ],
                );
                timestamps.begin(cmd, "gbuffer");
                let params = GBufferParams { view_proj: f.view_proj, eye: f.eye, forward: f.forward };
                passes::gbuffer::record(device, cmd, g, *gset, targets, gpu, &phong, rastered, &params);
                timestamps.end(cmd);
                // Attachment writes → storage-image reads in GENERAL (the layout storage images need);
                // the output image goes UNDEFINED → GENERAL for writing.
                let to_compute = |image| ImageTransition { image, from: attach, to: storage_read };
                barrier::images(
                    device,
                    cmd,
                    &[
                        to_compute(&targets.position),
                        to_compute(&targets.normal),
                        to_compute(&targets.material),
                        ImageTransition { image: &targets.output, from: output_from, to: storage_write },
                    ],
                );
                if let Some((c, set)) = cull {
                    timestamps.begin(cmd, "tile culling");
                    passes::tile_culling::record(device, cmd, c, *set, lighting_params, lit_rect);
                    timestamps.end(cmd);
                    // Tile-list writes → the lighting pass's reads.
                    barrier::memory(
                        device,
                        cmd,
                        (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE),
                        (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ),
                    );
                }
                timestamps.begin(cmd, "lighting");
                passes::lighting::record(device, cmd, l, *workgroup, *lset, lighting_params, lit_rect);
                timestamps.end(cmd);
                output_state = storage_write;
            }

            // 3. Raster half, over the lit image and the G-buffer's depth when there is one.
            if rastered {
                let (output_from, depth_from) = if deferred { (output_state, depth_attach) } else { (undefined, undefined) };
                barrier::images(
                    device,
                    cmd,
                    &[
                        ImageTransition { image: &targets.output, from: output_from, to: attach },
                        ImageTransition { image: &targets.depth, from: depth_from, to: depth_attach },
                    ],
                );
                timestamps.begin(cmd, "raster");
                let draws: Vec<_> =
                    raster.iter().map(|(method, list, (p, set))| (*method, list.as_slice(), p.as_ref(), *set)).collect();
                let params =
                    RasterParams { view_proj: f.view_proj, eye: f.eye, ambient: f.ambient, counts: [0, f.light_count(), 0, 0] };
                passes::raster_color::record(device, cmd, targets, gpu, &draws, &params, f.background, deferred);
                timestamps.end(cmd);
                output_state = attach;
            }

            // 4. Readback, with the G-buffer when asked for.
            let mut extra = Vec::new();
            if let Some(g) = &readback {
                let to_copy = |image| ImageTransition {
                    image,
                    from: storage_read,
                    to: (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
                };
                barrier::images(device, cmd, &[to_copy(&targets.position), to_copy(&targets.normal), to_copy(&targets.material)]);
                extra = vec![(&targets.position, &g.position), (&targets.normal, &g.normal), (&targets.material, &g.material)];
            }
            record_readback(self, cmd, targets, output_state, timestamps, &extra);
        })?;
        Ok(readback)
    }
}
