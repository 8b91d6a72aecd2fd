//! A view that f32 cannot render as the maths says is refused by the render itself, not only by the
//! command line: a square of half-extent 1e8 seen from 2 units (its vertices project ~1e8 image
//! half-widths beside the view, where lavapipe's rasteriser loses half the image) and a znear whose
//! reversed-Z depths are below the smallest normal f32 (flushed to the far plane: a black image).
//! Both `Context::render` and `Context::render_into` answer with one line naming the value, every
//! shading method, before anything is submitted; the same square framed whole renders.

mod common;

use glam::DVec3;
use illume::camera::{look_at, View};
use illume::error::ErrorClass;
use illume::options::{Shading, ShadingMethod};
use illume::scene::builtin::{directional_light, grid_quad, material};
use illume::scene::{Scene, SceneBuilder};
use illume::{Context, FrameTargets, GpuScene, RenderOptions};

const METHODS: [ShadingMethod; 4] = [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat, ShadingMethod::Forward];

/// A square of half-extent `half` in z = 0 under a directional light.
fn square(half: f64) -> Scene {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1));
    let m = b.material(material(1.0, DVec3::new(0.6, 0.5, 0.4), 0.3, 20.0));
    grid_quad(&mut b, DVec3::new(-half, -half, 0.0), DVec3::new(2.0 * half, 0.0, 0.0), DVec3::new(0.0, 2.0 * half, 0.0), 1, m);
    b.light(directional_light(DVec3::new(-0.3, 0.2, -1.0), 0.8));
    b.build().unwrap()
}

/// A 32² view from `height` above the origin, looking down, with near plane `znear`.
fn above(height: f64, znear: f64) -> View {
    View::new(&look_at(DVec3::new(0.0, 0.0, height), DVec3::ZERO, DVec3::Y, 0.9, znear), 32, 32)
}

fn with(method: ShadingMethod) -> RenderOptions {
    RenderOptions { shading: Shading::All(method), ..Default::default() }
}

/// Every method's render and render_into of `view` fail with one line containing `names`.
fn assert_refused(ctx: &Context, scene: &Scene, view: &View, names: &str) {
    let gpu = GpuScene::new(ctx, scene).unwrap();
    let targets = FrameTargets::new(ctx, view.width, view.height, Default::default()).unwrap();
    for method in METHODS {
        for result in [ctx.render(scene, &gpu, view, &with(method)), ctx.render_into(scene, &gpu, view, &with(method), &targets)]
        {
            let err = result.err().unwrap_or_else(|| panic!("{method:?}: rendered a view that should be refused"));
            let text = err.to_string();
            assert!(text.contains(names) && !text.contains('\n'), "{method:?}: {text}");
            assert_eq!(err.class(), ErrorClass::Input, "{text}");
        }
    }
    common::gpu::assert_clean(ctx, "refused renders");
}

#[test]
fn views_past_f32_range_are_refused_by_every_render_entry_and_the_framed_view_renders() {
    let ctx = common::gpu::context();
    let huge = square(1e8);
    assert_refused(&ctx, &huge, &above(2.0, 0.1), "image half-widths from the centre of the view");
    // The square 1e9 away with znear 1e-30: depths of 1e-39 would be flushed to the far plane.
    assert_refused(&ctx, &square(1e9), &above(1e9, 1e-30), "is below the smallest normal f32");

    // The same square framed whole renders, and the context is unharmed by the refusals.
    let framed = above(2.4e8, 1e6);
    framed.check_range(&huge).unwrap();
    let gpu = GpuScene::new(&ctx, &huge).unwrap();
    for method in METHODS {
        let out = ctx.render(&huge, &gpu, &framed, &with(method)).unwrap();
        assert!(out.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "{method:?}: non-finite pixels");
        // The square spans 86 % of the view's width and height, centred: about 74 % of the pixels.
        let lit = out.pixels.iter().filter(|p| p[0] > 0.0).count() as f64 / out.pixels.len() as f64;
        assert!((0.6..0.9).contains(&lit), "{method:?}: {lit} of the view shows the square");
    }
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "views past f32 range");
}
