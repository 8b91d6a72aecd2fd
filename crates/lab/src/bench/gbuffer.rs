//! What each G-buffer layout costs in accuracy: every layout against the most precise one
//! (RGBA32F positions and normals), Phong shading on the built-in scenes, so only the G-buffer's
//! own rounding is measured. The default layout is the smallest whose error stays below
//! [`DEFAULT_BOUND`] on all of them (checked by crates/lab/tests/gbuffer_layouts.rs).

use illume::camera::View;
use illume::compare::max_abs_diff;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::RenderOptions;
use illume::renderer::Context;
use illume::scene::builtin::Builtin;
use illume::scene::Scene;
use illume::GpuScene;
use illume::Result;

/// The accuracy a layout must keep to be the default: half an 8-bit quantisation step (linear).
pub const DEFAULT_BOUND: f64 = 0.5 / 255.0;

pub fn all_layouts() -> Vec<GBufferLayout> {
    let mut v = Vec::new();
    for position in [PositionEncoding::Depth, PositionEncoding::F16, PositionEncoding::F32] {
        for normal in [NormalEncoding::Oct16, NormalEncoding::F16, NormalEncoding::F32] {
            v.push(GBufferLayout { position, normal });
        }
    }
    v.sort_by_key(|l| l.bytes_per_pixel());
    v
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct LayoutError {
    pub layout: String,
    pub bytes_per_pixel: u64,
    /// Max over the scenes of the largest per-pixel channel difference from the RGBA32F layout.
    pub max_error: f64,
    /// The scene where it is largest.
    pub worst_scene: String,
}

/// The built-in scenes with their views at `width`×`height`.
pub fn builtin_scenes(width: u32, height: u32) -> Result<Vec<(String, Scene, View)>> {
    let scenes = [
        ("auto scene (glossy n = 400)", Builtin::Auto { segments: 128 }),
        ("light field, 64 lights", Builtin::LightField { lights: 64, spheres_per_side: 4, segments: 64 }),
    ];
    scenes
        .into_iter()
        .map(|(name, builtin)| {
            let built = builtin.build()?;
            let view = built.view(width, height);
            Ok((name.to_string(), built.scene, view))
        })
        .collect()
}

pub fn measure(ctx: &Context, width: u32, height: u32) -> Result<Vec<LayoutError>> {
    let scenes = builtin_scenes(width, height)?;
    let precise = GBufferLayout { position: PositionEncoding::F32, normal: NormalEncoding::F32 };
    let mut results: Vec<LayoutError> = all_layouts()
        .into_iter()
        .map(|l| LayoutError {
            layout: format!("{:?} positions, {:?} normals", l.position, l.normal),
            bytes_per_pixel: l.bytes_per_pixel(),
            max_error: 0.0,
            worst_scene: String::new(),
        })
        .collect();
    for (name, scene, view) in &scenes {
        let gpu = GpuScene::new(ctx, scene)?;
        let render = |layout| ctx.render(scene, &gpu, view, &RenderOptions { layout, ..Default::default() });
        let reference = render(precise)?.pixels;
        for (layout, result) in all_layouts().into_iter().zip(results.iter_mut()) {
            let pixels = render(layout)?.pixels;
            let err = f64::from(max_abs_diff(&pixels, &reference, 3));
            if err > result.max_error {
                result.max_error = err;
                result.worst_scene = name.clone();
            }
        }
    }
    Ok(results)
}
