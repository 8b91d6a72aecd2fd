//! Texture sampling in f64, as the Vulkan specification defines it (chapter "Image Operations":
//! "Unnormalized Texel Coordinate Operations", "Wrapping Operation", "Texel Filtering"), so that the
//! truth renderer reads a texture exactly as an ideal GPU would.
//!
//! For a normalised coordinate (s, t) and an image of w × h texels, the unnormalised texel
//! coordinates are u = s·w, v = t·h. NEAREST reads texel (⌊u⌋, ⌊v⌋); LINEAR blends the four texels
//! i₀ = ⌊u − ½⌋, i₁ = i₀ + 1 (and j likewise) with weights α = frac(u − ½), β = frac(v − ½). Each
//! integer coordinate is wrapped on its own axis before the texel is read:
//!
//! * REPEAT: i mod w;
//! * MIRRORED_REPEAT: (w − 1) − mirror((i mod 2w) − w), mirror(n) = n for n ≥ 0, else −(1 + n);
//! * CLAMP_TO_EDGE: clamp(i, 0, w − 1);
//!
//! with mod the floored modulo (a − b·⌊a/b⌋). sRGB texels are decoded to linear (the exact
//! IEC 61966-2-1 EOTF) *before* filtering, as Vulkan requires of `*_SRGB` formats; alpha is always
//! t/255; a linear texture's channels are t/255.
//!
//! Only level 0 with the magnification filter is modelled: the accuracy tests draw every texture
//! magnified (more pixels than texels on screen), where Vulkan's LOD λ ≤ 0 selects the
//! magnification filter on level 0, so the GPU's LOD computation and mipmaps do not enter the
//! comparison.
//!
//! Rows are stored from the top: uv (0, 0) is the top-left corner of the top-left texel, whose
//! centre is at (0.5/w, 0.5/h).

use crate::scene::surface::{ColorSpace, Filter, Texture, Wrap};
use glam::{DVec2, DVec4};

/// The sRGB EOTF (IEC 61966-2-1): an encoded value in [0, 1] to linear.
pub fn srgb_decode(encoded: f64) -> f64 {
    if encoded <= 0.04045 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// The integer texel coordinate `i` wrapped into [0, size) by `wrap` (Vulkan's wrapping operation).
pub fn wrap_texel(i: i64, size: u32, wrap: Wrap) -> u32 {
    let size = i64::from(size);
    let wrapped = match wrap {
        Wrap::Repeat => i.rem_euclid(size),
        Wrap::MirroredRepeat => {
            let mirror = |n: i64| if n >= 0 { n } else { -(1 + n) };
            (size - 1) - mirror(i.rem_euclid(2 * size) - size)
        }
        Wrap::ClampToEdge => i.clamp(0, size - 1),
    };
    wrapped as u32
}

/// Texel (i, j) (already wrapped; row j from the top) as linear RGBA.
pub fn texel(texture: &Texture, i: u32, j: u32) -> DVec4 {
    let at = 4 * (j as usize * texture.width as usize + i as usize);
    let t = |c: usize| f64::from(texture.pixels[at + c]) / 255.0;
    let colour = |c: usize| match texture.color_space {
        ColorSpace::Srgb => srgb_decode(t(c)),
        ColorSpace::Linear => t(c),
    };
    DVec4::new(colour(0), colour(1), colour(2), t(3))
}

/// Samples `texture` through its sampler's wrap modes and magnification filter at the normalised
/// coordinate `uv`: linear RGBA. A non-finite coordinate reads as NaN (the caller's comparison then
/// fails loudly rather than reading an arbitrary texel).
pub fn sample(texture: &Texture, uv: DVec2) -> DVec4 {
    if !uv.is_finite() {
        return DVec4::NAN;
    }
    let sampler = texture.sampler;
    let (w, h) = (texture.width, texture.height);
    let u = uv.x * f64::from(w);
    let v = uv.y * f64::from(h);
    match sampler.mag {
        Filter::Nearest => {
            let i = wrap_texel(u.floor() as i64, w, sampler.wrap_s);
            let j = wrap_texel(v.floor() as i64, h, sampler.wrap_t);
            texel(texture, i, j)
        }
        Filter::Linear => {
            let (u0, v0) = (u - 0.5, v - 0.5);
            let (i0, j0) = (u0.floor(), v0.floor());
            let (alpha, beta) = (u0 - i0, v0 - j0);
            let (i0, j0) = (i0 as i64, j0 as i64);
            let read =
                |di: i64, dj: i64| texel(texture, wrap_texel(i0 + di, w, sampler.wrap_s), wrap_texel(j0 + dj, h, sampler.wrap_t));
            (1.0 - alpha) * (1.0 - beta) * read(0, 0)
                + alpha * (1.0 - beta) * read(1, 0)
                + (1.0 - alpha) * beta * read(0, 1)
                + alpha * beta * read(1, 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::surface::Sampler;

    /// A 4 × 2 linear texture whose red channel is the texel's column × 10 and green its row × 10
    /// (so every read names the texel it came from), alpha 255.
    fn numbered(color_space: ColorSpace, wrap: Wrap, mag: Filter) -> Texture {
        let (w, h) = (4u32, 2u32);
        let pixels = (0..h).flat_map(|j| (0..w).flat_map(move |i| [(i * 10) as u8, (j * 10) as u8, 7, 255])).collect();
        Texture {
            name: "numbered".into(),
            width: w,
            height: h,
            pixels,
            color_space,
            sampler: Sampler { wrap_s: wrap, wrap_t: wrap, mag, min: mag, mipmap: None },
        }
    }

    /// Which texel column a NEAREST read at u came from (the red channel's column × 10 / 255).
    fn column(t: &Texture, u: f64) -> u32 {
        (sample(t, DVec2::new(u, 0.25)).x * 255.0 / 10.0).round() as u32
    }

    #[test]
    fn wrap_modes_follow_the_spec_formulas() {
        // Hand-evaluated for size 4: REPEAT i mod 4; MIRRORED 0 1 2 3 | 3 2 1 0 | 0 ...; CLAMP.
        let cases: [(i64, u32, u32, u32); 10] = [
            // (i, repeat, mirrored, clamp)
            (0, 0, 0, 0),
            (3, 3, 3, 3),
            (4, 0, 3, 3),
            (5, 1, 2, 3),
            (7, 3, 0, 3),
            (8, 0, 0, 3),
            (-1, 3, 0, 0),
            (-2, 2, 1, 0),
            (-4, 0, 3, 0),
            (-5, 3, 3, 0),
        ];
        for (i, repeat, mirrored, clamp) in cases {
            assert_eq!(wrap_texel(i, 4, Wrap::Repeat), repeat, "repeat {i}");
            assert_eq!(wrap_texel(i, 4, Wrap::MirroredRepeat), mirrored, "mirrored {i}");
            assert_eq!(wrap_texel(i, 4, Wrap::ClampToEdge), clamp, "clamp {i}");
        }
    }

    #[test]
    fn nearest_reads_the_texel_containing_uv_for_every_wrap_mode() {
        // u · 4 texels: 0.1 → 0.4 (texel 0); 0.99 → 3.96 (3); 1.1 → 4.4 (4); −0.1 → −0.4 (−1);
        // −1.3 → −5.2 (−6); 2.6 → 10.4 (10).
        let cases: [(f64, u32, u32, u32); 6] =
            [(0.1, 0, 0, 0), (0.99, 3, 3, 3), (1.1, 0, 3, 3), (-0.1, 3, 0, 0), (-1.3, 2, 2, 0), (2.6, 2, 2, 3)];
        for (u, repeat, mirrored, clamp) in cases {
            for (wrap, want) in [(Wrap::Repeat, repeat), (Wrap::MirroredRepeat, mirrored), (Wrap::ClampToEdge, clamp)] {
                assert_eq!(column(&numbered(ColorSpace::Linear, wrap, Filter::Nearest), u), want, "{wrap:?} at u = {u}");
            }
        }
    }

    #[test]
    fn linear_blends_the_four_wrapped_neighbours() {
        // Row v = 0.5 of a 2-row texture lies exactly between the rows (β = ½): green = (0 + 10)/2/255.
        // u = 0.3 → 1.2 − 0.5 = 0.7: texels 0 and 1 with α = 0.7 → red = 7/255.
        let approx = |a: f64, b: f64| (a - b).abs() < 1e-12;
        for wrap in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
            let t = numbered(ColorSpace::Linear, wrap, Filter::Linear);
            let s = sample(&t, DVec2::new(0.3, 0.5));
            assert!(approx(s.x, 7.0 / 255.0) && approx(s.y, 5.0 / 255.0) && approx(s.w, 1.0), "{wrap:?}: {s}");
        }
        // Across the left edge, u = −0.05 → −0.2 − 0.5 = −0.7: i₀ = −1, α = 0.3, i₁ = 0.
        // REPEAT: −1 → 3 (red 30), 0 (red 0): 0.7·30 + 0.3·0 = 21. MIRRORED: −1 → 0: 0. CLAMP: 0.
        for (wrap, red) in [(Wrap::Repeat, 21.0), (Wrap::MirroredRepeat, 0.0), (Wrap::ClampToEdge, 0.0)] {
            let s = sample(&numbered(ColorSpace::Linear, wrap, Filter::Linear), DVec2::new(-0.05, 0.25));
            assert!(approx(s.x * 255.0, red), "{wrap:?} left edge: {} / 255, want {red}", s.x * 255.0);
        }
        // Beyond 1, u = 1.3 → 5.2 − 0.5 = 4.7: i₀ = 4, α = 0.7. REPEAT: 0, 1 → 0.3·0 + 0.7·10 = 7.
        // MIRRORED: 4 → 3, 5 → 2: 0.3·30 + 0.7·20 = 23. CLAMP: 3, 3 → 30.
        for (wrap, red) in [(Wrap::Repeat, 7.0), (Wrap::MirroredRepeat, 23.0), (Wrap::ClampToEdge, 30.0)] {
            let s = sample(&numbered(ColorSpace::Linear, wrap, Filter::Linear), DVec2::new(1.3, 0.25));
            assert!(approx(s.x * 255.0, red), "{wrap:?} beyond 1: {} / 255, want {red}", s.x * 255.0);
        }
        // At a texel centre LINEAR reads that texel alone: (2.5/4, 1.5/2) is texel (2, 1).
        let s = sample(&numbered(ColorSpace::Linear, Wrap::Repeat, Filter::Linear), DVec2::new(2.5 / 4.0, 0.75));
        assert!(approx(s.x * 255.0, 20.0) && approx(s.y * 255.0, 10.0), "{s}");
    }

    #[test]
    fn wrap_modes_have_their_symmetries_at_any_coordinate() {
        // REPEAT has period 1; MIRRORED_REPEAT is even about 0 and about 1 and has period 2;
        // CLAMP_TO_EDGE is constant beyond the last texel centre. Checked for both filters on a
        // random-looking texture, at coordinates that are not texel centres or edges.
        let mut t = numbered(ColorSpace::Srgb, Wrap::Repeat, Filter::Linear);
        t.pixels = (0..t.pixels.len()).map(|i| (i * 97 % 251) as u8).collect();
        let close = |a: DVec4, b: DVec4| (a - b).abs().max_element() < 1e-12;
        for mag in [Filter::Nearest, Filter::Linear] {
            for k in 0..40 {
                let uv = DVec2::new(-1.7 + 0.0913 * k as f64, 0.37 - 0.0571 * k as f64);
                let with =
                    |wrap| Texture { sampler: Sampler { wrap_s: wrap, wrap_t: wrap, mag, min: mag, mipmap: None }, ..t.clone() };
                let (r, m, c) = (with(Wrap::Repeat), with(Wrap::MirroredRepeat), with(Wrap::ClampToEdge));
                assert!(close(sample(&r, uv), sample(&r, uv + DVec2::new(1.0, -3.0))), "{mag:?} repeat at {uv}");
                assert!(close(sample(&m, uv), sample(&m, -uv)), "{mag:?} mirrored about 0 at {uv}");
                assert!(close(sample(&m, uv), sample(&m, DVec2::splat(2.0) - uv)), "{mag:?} mirrored about 1 at {uv}");
                assert!(close(sample(&m, uv), sample(&m, uv + DVec2::new(2.0, -4.0))), "{mag:?} mirrored period at {uv}");
                let clamped = DVec2::new(uv.x.clamp(0.5 / 4.0, 3.5 / 4.0), uv.y.clamp(0.5 / 2.0, 1.5 / 2.0));
                if mag == Filter::Linear {
                    assert!(close(sample(&c, uv), sample(&c, clamped)), "clamp at {uv}");
                }
            }
        }
    }

    #[test]
    fn srgb_texels_are_decoded_before_filtering() {
        // The standard's known points: 0 → 0, 1 → 1, 0.5 → 0.214 041; the linear segment below 0.04045.
        assert_eq!(srgb_decode(0.0), 0.0);
        assert!((srgb_decode(1.0) - 1.0).abs() < 1e-15);
        assert!((srgb_decode(0.5) - 0.214_041_140_5).abs() < 1e-9);
        assert!((srgb_decode(0.04) - 0.04 / 12.92).abs() < 1e-15);
        // Two texels 0 and 255 blended half-and-half: decode-then-filter gives 0.5 (filtering the
        // encoded values would give srgb_decode(0.5) = 0.214).
        let t = Texture {
            name: "black-white".into(),
            width: 2,
            height: 1,
            pixels: vec![0, 0, 0, 0, 255, 255, 255, 255],
            color_space: ColorSpace::Srgb,
            sampler: Sampler { wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge, ..Sampler::default() },
        };
        let s = sample(&t, DVec2::new(0.5, 0.5));
        assert!((s.x - 0.5).abs() < 1e-12 && (s.w - 0.5).abs() < 1e-12, "{s}");
        // An sRGB texel of 10 decodes through the linear segment; alpha stays t/255.
        let t = Texture { pixels: vec![10, 128, 200, 128], width: 1, ..t };
        let s = sample(&t, DVec2::new(0.5, 0.5));
        assert!((s.x - 10.0 / 255.0 / 12.92).abs() < 1e-15, "{s}");
        assert!((s.y - srgb_decode(128.0 / 255.0)).abs() < 1e-15 && (s.w - 128.0 / 255.0).abs() < 1e-15, "{s}");
        assert!(sample(&t, DVec2::new(f64::NAN, 0.5)).is_nan());
    }
}
