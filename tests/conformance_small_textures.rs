//! Textures against the device's effective maxImageDimension2D: a texture larger than the device
//! allows (VUID-VkImageCreateInfo-extent-02252) is uploaded halved until it fits, with one warning,
//! and renders as the same texture made at that size by hand does on a device without the limit.

mod common;

use glam::DVec3;
use illume::camera::{camera_to_world, View};
use illume::scene::surface::{ColorSpace, Filter, Sampler, Wrap};
use illume::scene::{
    Attenuation, Camera, Light, LightKind, Material, MaterialInputs, Projection, Scene, SceneBuilder, SurfaceVertex, Texture,
    TextureRef,
};
use illume::{GpuScene, RenderOptions};

/// The device's limit, and the image's side: one pixel per texel of the texture that fits.
const SIDE: u32 = 8;

/// The colour of block (x, y) of the 8 × 8 blocks (sRGB codes, opaque).
fn block(x: u32, y: u32) -> [u8; 4] {
    [(x * 31 + 7) as u8, (y * 29 + 11) as u8, ((x ^ y) * 17 + 40) as u8, 255]
}

/// A `side` × `side` texture of 8 × 8 blocks of one colour each, nearest-filtered, no mipmaps.
fn blocks(side: u32) -> Texture {
    let per = side / SIDE;
    let pixels = (0..side).flat_map(|y| (0..side).flat_map(move |x| block(x / per, y / per))).collect();
    let nearest = Sampler {
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmap: None,
    };
    Texture {
        name: format!("texture 0 `blocks {side}`"),
        width: side,
        height: side,
        pixels,
        color_space: ColorSpace::Srgb,
        sampler: nearest,
    }
}

/// A plane over [−1, 1]² with `texture` as its base colour, lit from straight above.
fn scene(texture: Texture) -> Scene {
    let mut b = SceneBuilder::new().background(DVec3::ZERO);
    let inputs = MaterialInputs { base_color: Some(TextureRef::new(0)), ..MaterialInputs::default() };
    let m = b.material(Material {
        name: None,
        ka: DVec3::ZERO,
        kd: DVec3::ONE,
        ks: DVec3::ZERO,
        shininess: 1.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs,
    });
    b.quad(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), m);
    b.light(Light {
        name: None,
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: DVec3::NEG_Z,
        intensity: DVec3::ONE,
        attenuation: Attenuation::Khr { range: None },
    });
    b.texture(texture);
    let mut scene = b.build().expect("valid scene");
    let uv = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    scene.surface = uv.iter().map(|&uv| SurfaceVertex { uv: [uv, uv], color: [1.0; 4], tangent: [1.0, 0.0, 0.0, 1.0] }).collect();
    scene
}

fn view() -> View {
    let camera = Camera {
        name: None,
        camera_to_world: camera_to_world(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y),
        projection: Projection::Orthographic { ymag: 1.0, znear: 0.1, zfar: 10.0 },
    };
    View::new(&camera, SIDE, SIDE)
}

#[test]
fn a_texture_larger_than_max_image_dimension_2d_is_halved_until_it_fits_with_one_warning() {
    // The reference: the 8 × 8 texture, on a device without the limit.
    let ctx = common::gpu::context();
    let small = scene(blocks(SIDE));
    let gpu = GpuScene::new(&ctx, &small).unwrap();
    assert!(gpu.surface.as_ref().unwrap().textures.warnings.is_empty());
    let reference = ctx.render(&small, &gpu, &view(), &RenderOptions::default()).unwrap().pixels;
    common::gpu::assert_clean(&ctx, "the 8 × 8 texture");
    drop((gpu, ctx));

    // 32 × 32 of the same blocks (4 × 4 texels each: halving twice averages equal texels) on a
    // device whose images are at most 8 texels a side.
    let ctx = common::gpu::restricted(|c| c.limits.max_image_dimension2_d = SIDE);
    let large = scene(blocks(32));
    let gpu = GpuScene::new(&ctx, &large).expect("the upload fits the texture to the device");
    let textures = &gpu.surface.as_ref().unwrap().textures;
    let sizes: Vec<_> = textures.extents().iter().map(|e| (e.width, e.height)).collect();
    assert_eq!(sizes, [(SIDE, SIDE), (1, 1)], "the images made");
    let warnings = &textures.warnings;
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    for part in ["texture 0 `blocks 32`", "32 × 32", "maxImageDimension2D (8)", "8 × 8"] {
        assert!(warnings[0].contains(part), "{part:?} not in {:?}", warnings[0]);
    }
    let image = ctx.render(&large, &gpu, &view(), &RenderOptions::default()).unwrap().pixels;
    common::gpu::assert_clean(&ctx, "the 32 × 32 texture on an 8-texel device");
    assert_eq!(image, reference);
    // Not trivially: the blocks differ from each other on screen.
    assert_ne!(image[0], image[image.len() - 1]);
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "the downscaled texture");
}
