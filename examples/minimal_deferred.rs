//! The smallest complete deferred frame on illume's Vulkan layer, as a walkthrough in ten steps: a
//! UV sphere is rasterised into a G-buffer (camera-relative position and normal, RGBA32F, plus
//! depth), a compute pass lights every pixel with illume's lighting equation (glsl/lighting.glsl,
//! included by glsl/examples/minimal.comp) under one point light, and the lit image is copied to
//! host memory and written as a PNG.
//!
//! ```sh
//! cargo run --example minimal_deferred -- out.png    # default: minimal_deferred.png
//! ```
//!
//! It checks itself and exits non-zero when either check fails:
//! - the validation layer, with synchronization validation, reported nothing (a missing or wrong
//!   barrier is a synchronization hazard);
//! - the centre pixel is within 2/255 in every channel of the equation evaluated in f64 on the CPU
//!   (`illume::reference::lighting::f64::shade`). The image is 255 pixels square, so the centre pixel's
//!   ray is the optical axis; it meets the sphere at (0, 0, 1), a vertex of the mesh facing the
//!   camera, where the G-buffer's position and normal are exact.

use anyhow::{bail, Context as _, Result};
use ash::vk;
use glam::{DVec3, Mat4, Vec3};
use illume::gpu::interface::{attenuation, falloff, light_kind, specular};
use illume::gpu::reflection::{examples_minimal_comp as b, spec, variant};
use illume::gpu::{GpuLight, GpuMaterial};
use illume::output::{to_rgb8, Transfer};
use illume::scene::{Attenuation, Light, LightKind, Material};
use illume::vulkan::commands::{copy_buffer, copy_image_to_buffer};
use illume::vulkan::descriptors::PoolCounts;
use illume::vulkan::pipeline::{Blending, GraphicsTargets, VertexLayout};
use illume::vulkan::{Access, Buffer, Commands, DescriptorPool, Device, DeviceSelector, Image, Instance, MemoryLocation};
use illume::vulkan::{Pipeline, Tracker, Use};
use illume::SpecularModel;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

/// Odd, so that the centre pixel's centre lies on the optical axis.
const SIZE: u32 = 255;
const EYE: DVec3 = DVec3::new(0.0, 0.0, 3.0);
const G_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// One vertex as the vertex buffer holds it.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
}

/// How vertex input reads [`Vertex`]: the pipeline matches each `in_NAME` of minimal.vert to `NAME`.
const VERTEX_LAYOUT: VertexLayout = VertexLayout {
    buffers: &[(
        size_of::<Vertex>() as u32,
        &[
            ("position", std::mem::offset_of!(Vertex, position) as u32, vk::Format::R32G32B32_SFLOAT),
            ("normal", std::mem::offset_of!(Vertex, normal) as u32, vk::Format::R32G32B32_SFLOAT),
        ],
    )],
};

/// `ViewParams` in minimal.vert.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewParams {
    view_proj: [f32; 16],
    eye: [f32; 4],
}

/// `ShadingParams` in minimal.comp.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ShadingParams {
    material: GpuMaterial,
    ambient: [f32; 4],
    background: [f32; 4],
}

fn main() -> ExitCode {
    env_logger::init();
    let path = std::env::args_os().nth(1).map_or_else(|| PathBuf::from("minimal_deferred.png"), PathBuf::from);
    match run(&path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("minimal_deferred: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(path: &Path) -> Result<()> {
    // The scene: one material, one point light above and to the right of the camera, ambient light.
    let material = Material {
        name: None,
        ka: DVec3::new(0.8, 0.3, 0.2),
        kd: DVec3::new(0.8, 0.3, 0.2),
        ks: DVec3::splat(0.3),
        shininess: 32.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    };
    let light = Light {
        name: None,
        kind: LightKind::Point,
        position: DVec3::new(2.0, 2.5, 4.0),
        direction: DVec3::ZERO,
        intensity: DVec3::splat(20.0),
        attenuation: Attenuation::Khr { range: None },
    };
    let ambient = DVec3::splat(0.1);

    // 1. Instance with the validation layer. Instance::new(true) also enables synchronization
    //    validation, which checks every barrier against the accesses around it. The log is cloned so
    //    that it can still be read once every Vulkan object, the device and the instance are gone.
    let instance = Instance::new(true)?;
    let validation = instance.validation.clone();
    let centre = {
        // 2. Device: a hardware GPU if there is one, else lavapipe; one queue that does graphics and
        //    compute, with dynamic rendering and synchronization2 (Vulkan 1.3 core) enabled.
        let device = Device::new(Arc::new(instance), &DeviceSelector::Auto)?;
        println!("device: {}", device.info.name);

        // 3. Upload. Device-local memory is the fastest for the GPU but need not be host-visible (on a
        //    discrete GPU it is not), so the mesh goes through a host-visible staging buffer and a copy.
        //    Vertices and indices share one buffer; the indices start after the vertices.
        let (vertices, indices) = uv_sphere(32, 64);
        let vertex_bytes = std::mem::size_of_val(vertices.as_slice()) as u64;
        let mesh_bytes = vertex_bytes + std::mem::size_of_val(indices.as_slice()) as u64;
        let mut staging =
            Buffer::new(&device, mesh_bytes, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::Staging, "staging")?;
        staging.write(&[bytemuck::cast_slice::<Vertex, u8>(&vertices), bytemuck::cast_slice(&indices)].concat())?;
        let usage = vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::INDEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let mesh = Buffer::new(&device, mesh_bytes, usage, MemoryLocation::GpuOnly, "mesh")?;
        // The light is small and, in a real renderer, rewritten every frame: the shader reads it from
        // host-visible memory directly. Its position is camera-relative, computed in f64.
        let v4 = |v: DVec3| v.as_vec3().extend(0.0).to_array();
        let gpu_light = GpuLight {
            position: v4(light.position - EYE),
            direction: [0.0; 4], // a point light has no direction; w = 0: no KHR range
            intensity: v4(light.intensity),
            spot: [0.0; 4],
            atten: [0.0; 4], // the polynomial coefficients (unused by KHR attenuation)
            kind: [light_kind::POINT, attenuation::KHR, falloff::SMOOTH, 0],
        };
        let lights_bytes = size_of::<GpuLight>() as u64;
        let mut lights =
            Buffer::new(&device, lights_bytes, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu, "lights")?;
        lights.write(&[gpu_light])?;

        // 4. Images, all device-local and optimally tiled. Position and normal are colour attachments
        //    for the G-buffer pass and storage images for the lighting pass; the lit image is written
        //    as a storage image and copied out; the readback buffer prefers HOST_CACHED memory, where
        //    the CPU reads fast.
        use vk::ImageUsageFlags as U;
        let extent = vk::Extent2D { width: SIZE, height: SIZE };
        let position = Image::new_2d(&device, extent, G_FORMAT, U::COLOR_ATTACHMENT | U::STORAGE, "g_position")?;
        let normal = Image::new_2d(&device, extent, G_FORMAT, U::COLOR_ATTACHMENT | U::STORAGE, "g_normal")?;
        let depth = Image::new_2d(&device, extent, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT, "depth")?;
        let lit = Image::new_2d(&device, extent, G_FORMAT, U::STORAGE | U::TRANSFER_SRC, "lit")?;
        let pixels = (SIZE * SIZE) as usize;
        let readback_bytes = (pixels * size_of::<[f32; 4]>()) as u64;
        let readback =
            Buffer::new(&device, readback_bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "readback")?;

        // 5. Pipelines, from the SPIR-V build.rs compiled and reflected: the set layouts, push-constant
        //    ranges and vertex input come from the shaders' declarations. The specular model is a
        //    specialisation constant, fixed when the pipeline is made (no per-pixel branch on it). No
        //    pipeline cache: these pipelines are made once.
        let cache = vk::PipelineCache::null();
        let (vs, fs, cs) =
            (variant("examples/minimal.vert")?, variant("examples/minimal.frag")?, variant("examples/minimal.comp")?);
        let targets =
            GraphicsTargets { color_formats: &[G_FORMAT, G_FORMAT], depth_format: DEPTH_FORMAT, blending: Blending::Opaque };
        let gbuffer = Pipeline::graphics(&device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &[], "minimal gbuffer")?;
        let constants = [(spec::SPECULAR_MODEL, specular::BLINN_PHONG)];
        let lighting = Pipeline::compute(&device, cache, cs, &constants, "minimal lighting")?;

        // 6. The lighting pass's descriptor set, bound by the GLSL names (a wrong kind, a storage image
        //    of another format than the shader declares, or a binding left out is an error here). The
        //    G-buffer shaders read only vertices and push constants: they need no set.
        let pool = DescriptorPool::new(&device, PoolCounts::of(&lighting), "minimal descriptors")?;
        let set = pool
            .set(&lighting)
            .storage_image(b::G_POSITION, &position)
            .storage_image(b::G_NORMAL, &normal)
            .storage_image(b::OUT_COLOR, &lit)
            .storage_buffer(b::LIGHTS, &lights)
            .write("minimal lighting set")?;

        // Reversed-Z (depth 1 at the near plane, 0 infinitely far: float precision where depths crowd)
        // with y flipped, since Vulkan's clip space points y down. The camera looks down −Z unrotated.
        let projection = Mat4::perspective_infinite_reverse_rh(45f32.to_radians(), 1.0, 0.1);
        let view = ViewParams {
            view_proj: (Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0)) * projection).to_cols_array(),
            eye: EYE.as_vec3().extend(1.0).to_array(),
        };
        let shading =
            ShadingParams { material: GpuMaterial::new(&material), ambient: v4(ambient), background: [0.02, 0.02, 0.03, 0.0] };

        // 7. Recording, in one command buffer. Each step declares how it uses each resource, and the
        //    Tracker records the barrier from that resource's previous use: the stages to wait for, the
        //    writes to make visible, the layout change. Host writes made before vkQueueSubmit are
        //    visible to it, so the staging and light buffers' first GPU reads need none.
        // 8. Submit and wait: Commands::run begins the command buffer, records it with the closure,
        //    ends it, submits it and waits on a fence, so the frame is complete when it returns.
        let mut commands = Commands::new(&device)?;
        commands.run("minimal frame", |cmd| {
            let mut tracker = Tracker::default();
            tracker.transition(
                &device,
                cmd,
                "upload",
                &[Use::buffer(&staging, Access::TransferRead), Use::buffer(&mesh, Access::TransferWrite)],
            );
            copy_buffer(&device, cmd, &staging, &mesh, mesh_bytes);

            // Vertex input waits for the copy; the attachments go from UNDEFINED (their contents do
            // not matter: they are cleared) to the attachment layouts.
            tracker.transition(
                &device,
                cmd,
                "gbuffer",
                &[
                    Use::buffer(&mesh, Access::VertexInput),
                    Use::image(&position, Access::ColorAttachmentWrite),
                    Use::image(&normal, Access::ColorAttachmentWrite),
                    Use::image(&depth, Access::DepthAttachmentReadWrite),
                ],
            );
            let attachment = |image: &Image, access: Access, clear: vk::ClearValue| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(image.view)
                    .image_layout(access.info().layout)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .clear_value(clear)
            };
            let zero = vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } };
            let colors = [&position, &normal]
                .map(|image| attachment(image, Access::ColorAttachmentWrite, zero).store_op(vk::AttachmentStoreOp::STORE));
            // Reversed-Z clears depth to 0 (infinitely far); nothing reads depth after the pass.
            let far = vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } };
            let depth_attachment =
                attachment(&depth, Access::DepthAttachmentReadWrite, far).store_op(vk::AttachmentStoreOp::DONT_CARE);
            let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
            let rendering = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&colors)
                .depth_attachment(&depth_attachment);
            let viewport =
                vk::Viewport { x: 0.0, y: 0.0, width: SIZE as f32, height: SIZE as f32, min_depth: 0.0, max_depth: 1.0 };
            // SAFETY: `cmd` is recording outside a rendering instance; the attachments are in the layouts
            // named above (the barrier just recorded put them there); the pipeline and mesh live until
            // the fence signals.
            unsafe {
                device.raw.cmd_begin_rendering(cmd, &rendering);
                device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, gbuffer.raw);
            }
            gbuffer.push(cmd, &view);
            // SAFETY: inside the rendering instance, with the pipeline bound; the index range lies in
            // the mesh buffer, whose index offset is a multiple of 4.
            unsafe {
                device.raw.cmd_set_viewport(cmd, 0, &[viewport]);
                device.raw.cmd_set_scissor(cmd, 0, &[area]);
                device.raw.cmd_bind_vertex_buffers(cmd, 0, &[mesh.raw], &[0]);
                device.raw.cmd_bind_index_buffer(cmd, mesh.raw, vertex_bytes, vk::IndexType::UINT32);
                device.raw.cmd_draw_indexed(cmd, indices.len() as u32, 1, 0, 0, 0);
                device.raw.cmd_end_rendering(cmd);
            }

            // The compute shader waits for the attachment writes and reads them in GENERAL, the layout
            // storage images need; the lit image is written whole, so its old contents are discarded.
            tracker.transition(
                &device,
                cmd,
                "lighting",
                &[
                    Use::image(&position, Access::ComputeShaderRead),
                    Use::image(&normal, Access::ComputeShaderRead),
                    Use::image(&lit, Access::ComputeShaderWrite),
                    Use::buffer(&lights, Access::ComputeShaderRead),
                ],
            );
            lighting.bind(cmd, set);
            lighting.push(cmd, &shading);
            // One dispatch: a 255² image is far within the 65535 workgroups a side every device takes
            // (a larger grid would go in Pipeline::pieces, each piece's offset pushed).
            lighting.dispatch(cmd, lighting.groups([SIZE, SIZE])).expect("255² is within every device's workgroup count");

            // 9. Readback: the copy waits for the compute writes and reads in TRANSFER_SRC_OPTIMAL; the
            //    last barrier makes its writes visible to the host, which reads them after the fence.
            tracker.transition(
                &device,
                cmd,
                "readback",
                &[Use::image(&lit, Access::TransferRead), Use::buffer(&readback, Access::TransferWrite)],
            );
            copy_image_to_buffer(&device, cmd, &lit, &readback);
            tracker.transition(&device, cmd, "host", &[Use::buffer(&readback, Access::HostRead)]);
        })?;

        let lit_pixels: Vec<[f32; 4]> = readback.read(pixels)?;
        let rgb = to_rgb8(&lit_pixels, Transfer::Srgb);
        image::save_buffer(path, &rgb, SIZE, SIZE, image::ColorType::Rgb8).with_context(|| path.display().to_string())?;
        println!("wrote {}", path.display());
        lit_pixels[(SIZE / 2 * SIZE + SIZE / 2) as usize]
    }; // Every Vulkan object is destroyed here, the device last (each holds an Arc of it).

    // 10. The checks: no validation message, then the centre pixel against the f64 reference at
    //     the sphere's nearest point, (0, 0, 1), whose normal is +Z.
    let messages = validation.take();
    for m in &messages {
        eprintln!("validation: {m}");
    }
    if !messages.is_empty() {
        bail!("the validation layer reported {} message(s)", messages.len());
    }
    // The f64 reference equation, with world-space lights (relative to the origin, not the eye).
    use illume::reference::lighting::f64 as eq;
    let lights = [eq::Light::camera_relative(&light, DVec3::ZERO)];
    let reference = eq::shade(&lights, &(&material).into(), ambient, SpecularModel::BlinnPhong, DVec3::Z, DVec3::Z, EYE);
    let error = (0..3).map(|c| (centre[c] as f64 - reference[c]).abs()).fold(0.0, f64::max);
    println!("centre pixel {:?}, reference {:?}: largest difference {error:.2e}", &centre[..3], reference.to_array());
    if error > 2.0 / 255.0 {
        bail!("the centre pixel differs from the reference by {:.2}/255 (at most 2/255 allowed)", error * 255.0);
    }
    Ok(())
}

/// A unit sphere about the origin, `rings` from pole (+Y) to pole and `segments` around; a unit
/// sphere's normal is its position. With even counts the vertex of ring `rings / 2`, segment 0 is
/// (0, 0, 1). The pole rows' triangles are degenerate halves, which rasterise to nothing.
fn uv_sphere(rings: u32, segments: u32) -> (Vec<Vertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..=segments {
            let phi = std::f64::consts::TAU * s as f64 / segments as f64;
            let p = [(theta.sin() * phi.sin()) as f32, theta.cos() as f32, (theta.sin() * phi.cos()) as f32];
            vertices.push(Vertex { position: p, normal: p });
        }
    }
    let row = segments + 1;
    let quad = |r: u32, s: u32| {
        let (a, b) = (r * row + s, (r + 1) * row + s);
        [a, b, a + 1, a + 1, b, b + 1]
    };
    let indices = (0..rings).flat_map(|r| (0..segments).flat_map(move |s| quad(r, s))).collect();
    (vertices, indices)
}
