//! Comparing images: a GPU image against the f64 truth over the pixels the analytic surfaces cover
//! ([`compare`]) or over every pixel ([`compare_whole`]), and two GPU images pixel by pixel
//! ([`max_abs_diff`]).
//!
//! Per pixel the error is the largest absolute channel difference in linear values (so "2/255" means
//! what it means for an 8-bit linear image), or, with [`Levels::Srgb8`], in the 8-bit sRGB-encoded
//! levels a PNG would store, divided by 255 (so "2/255" is two output levels). Pixels the truth does not cover are left out (the
//! silhouette of a tessellated mesh is measured by coverage, not by colour). A NaN or infinite value
//! is an infinite error, never a skipped one: `f64::max` and `f32::max` drop NaN, so every comparison
//! here tests finiteness before it folds.

use crate::output::{quantise, Transfer};
use crate::reference::TruthImage;
use glam::DVec3;

#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct ErrorStats {
    /// Pixels the truth covers.
    pub covered: usize,
    /// Covered pixels the GPU image left as background (mesh silhouette inside the true one).
    pub missed: usize,
    pub rmse: f64,
    pub max: f64,
    pub p99: f64,
    pub p999: f64,
    /// Fraction of covered pixels with error ≤ 2/255.
    pub within_2_255: f64,
    /// Truth's brightest pixel (max channel) and the GPU's value at the same pixel, and the GPU's
    /// brightest covered pixel: how much of the specular peak survives.
    pub truth_peak: f64,
    pub gpu_at_truth_peak: f64,
    pub gpu_peak: f64,
}

impl ErrorStats {
    /// 1 − (GPU peak / truth peak), clamped at 0 from below: 0 = the highlight survives, 1 = lost.
    pub fn highlight_loss(&self) -> f64 {
        if self.truth_peak <= 0.0 {
            0.0
        } else {
            (1.0 - self.gpu_peak / self.truth_peak).max(0.0)
        }
    }
}

fn max_channel(v: DVec3) -> f64 {
    v.max_element()
}

/// The values a pixel's error is measured in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Levels {
    /// Linear values as rendered.
    Linear,
    /// Both values clamped to [0, 1], sRGB-encoded and quantised to 8 bits as the default PNG output
    /// does ([`crate::output::quantise`]); the error is the level difference / 255.
    Srgb8,
}

/// Compares `gpu` (linear RGBA, row-major) with `truth` over the truth's covered pixels. `background`
/// is what the GPU writes where it has no geometry (to count missed pixels).
pub fn compare(gpu: &[[f32; 4]], truth: &TruthImage, background: DVec3) -> ErrorStats {
    compare_in(gpu, truth, background, Levels::Linear)
}

/// [`compare`] with the errors measured in `levels`.
pub fn compare_in(gpu: &[[f32; 4]], truth: &TruthImage, background: DVec3, levels: Levels) -> ErrorStats {
    let mut errors = Vec::with_capacity(gpu.len());
    let mut s = ErrorStats::default();
    let mut peak_index = None;
    for (i, (g, t)) in gpu.iter().zip(&truth.pixels).enumerate() {
        let Some(t) = t else { continue };
        let g3 = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        if g3 == background.as_vec3().as_dvec3() {
            s.missed += 1;
        }
        errors.push(pixel_error_in(g3, *t, levels));
        if max_channel(*t) > s.truth_peak {
            s.truth_peak = max_channel(*t);
            peak_index = Some(i);
        }
        s.gpu_peak = s.gpu_peak.max(max_channel(g3));
    }
    s.covered = errors.len();
    if let Some(i) = peak_index {
        let g = gpu[i];
        s.gpu_at_truth_peak = (g[0].max(g[1]).max(g[2])) as f64;
    }
    summarise(errors, s)
}

/// Compares `gpu` with `truth` over every pixel: where the truth has no surface, against
/// `background`. For scenes whose surfaces the rasteriser and the ray caster agree on, such as
/// planes filling the view: silhouettes count, but no pixel is left out.
pub fn compare_whole(gpu: &[[f32; 4]], truth: &TruthImage, background: DVec3) -> ErrorStats {
    let errors = gpu
        .iter()
        .zip(&truth.pixels)
        .map(|(g, t)| pixel_error(DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64), t.unwrap_or(background)))
        .collect();
    summarise(errors, ErrorStats { covered: truth.pixels.len(), ..Default::default() })
}

/// The error of every pixel the truth covers, in order.
pub fn covered_errors(gpu: &[[f32; 4]], truth: &TruthImage) -> Vec<f64> {
    gpu.iter()
        .zip(&truth.pixels)
        .filter_map(|(g, t)| t.map(|t| pixel_error(DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64), t)))
        .collect()
}

/// A pixel's error: the largest channel difference; +Inf if any channel is not finite (tested before
/// max_element, which would drop a NaN channel).
pub fn pixel_error(gpu: DVec3, truth: DVec3) -> f64 {
    pixel_error_in(gpu, truth, Levels::Linear)
}

/// [`pixel_error`] in `levels`; +Inf if any channel of either value is not finite (tested before
/// quantising, which would map NaN to level 0 and clamp infinities to a level).
pub fn pixel_error_in(gpu: DVec3, truth: DVec3, levels: Levels) -> f64 {
    let d = gpu - truth;
    if !d.is_finite() {
        return f64::INFINITY;
    }
    match levels {
        Levels::Linear => d.abs().max_element(),
        Levels::Srgb8 => {
            let level = |c: f64| f64::from(quantise(c as f32, Transfer::Srgb));
            (0..3).map(|c| (level(gpu[c]) - level(truth[c])).abs()).fold(0.0, f64::max) / 255.0
        }
    }
}

/// Fills in the statistics of `errors`.
fn summarise(mut errors: Vec<f64>, mut s: ErrorStats) -> ErrorStats {
    if errors.is_empty() {
        return s;
    }
    s.rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    s.within_2_255 = errors.iter().filter(|&&e| e <= 2.0 / 255.0).count() as f64 / errors.len() as f64;
    errors.sort_by(f64::total_cmp);
    s.max = *errors.last().unwrap_or(&0.0);
    s.p99 = percentile(&errors, 0.99);
    s.p999 = percentile(&errors, 0.999);
    s
}

/// The `q` quantile (0 to 1) of values sorted ascending: the element at rank ⌊n·q⌋ (the largest for
/// q = 1); NaN for no values.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() as f64 * q) as usize).min(sorted.len() - 1)]
}

/// The largest absolute difference between `a` and `b` over each pixel's first `channels` channels
/// (3: colour only; 4: alpha too). +Inf when the images cannot be equal: a NaN or infinite value in
/// any channel of either image, or images of different sizes.
pub fn max_abs_diff(a: &[[f32; 4]], b: &[[f32; 4]], channels: usize) -> f32 {
    if a.len() != b.len() || a.iter().chain(b).any(|p| p.iter().any(|c| !c.is_finite())) {
        return f32::INFINITY;
    }
    a.iter().zip(b).map(|(a, b)| (0..channels).map(|c| (a[c] - b[c]).abs()).fold(0.0f32, f32::max)).fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn metrics_on_a_known_difference() {
        let truth = TruthImage {
            width: 4,
            height: 1,
            pixels: vec![Some(DVec3::splat(0.5)), Some(DVec3::splat(1.0)), None, Some(DVec3::ZERO)],
        };
        let gpu = [[0.5, 0.5, 0.5, 1.0], [0.9, 1.0, 1.0, 1.0], [7.0, 7.0, 7.0, 1.0], [0.0, 0.0, 0.0, 1.0]];
        let s = compare(&gpu, &truth, DVec3::ZERO);
        assert_eq!(s.covered, 3);
        assert_eq!(s.missed, 1);
        assert!((s.max - 0.1).abs() < 1e-6);
        assert!((s.rmse - (0.01f64 / 3.0).sqrt()).abs() < 1e-6);
        assert!((s.within_2_255 - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.truth_peak, 1.0);
        assert!((s.gpu_at_truth_peak - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_non_finite_gpu_pixel_is_an_infinite_error() {
        let truth = TruthImage { width: 3, height: 1, pixels: vec![Some(DVec3::splat(0.5)); 3] };
        // One NaN channel (which DVec3::max_element alone would drop), and one +Inf channel.
        for bad in [[f32::NAN, 0.5, 0.5, 1.0], [0.5, 0.5, f32::INFINITY, 1.0]] {
            let gpu = [[0.5, 0.5, 0.5, 1.0], bad, [0.5, 0.5, 0.5, 1.0]];
            let s = compare(&gpu, &truth, DVec3::ZERO);
            assert_eq!(s.covered, 3, "{bad:?}");
            assert_eq!(s.max, f64::INFINITY, "{bad:?}");
            assert_eq!(s.rmse, f64::INFINITY, "{bad:?}");
            assert!((s.within_2_255 - 2.0 / 3.0).abs() < 1e-12, "{bad:?}");
        }
    }

    #[test]
    fn max_abs_diff_fails_on_nan_inf_and_size() {
        let good = [[0.25, 0.5, 0.75, 1.0]; 4];
        let mut near = good;
        near[2][1] += 0.125;
        assert_eq!(max_abs_diff(&good, &good, 4), 0.0);
        assert_eq!(max_abs_diff(&good, &near, 3), 0.125);
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for channel in [0, 3] {
                let mut broken = good;
                broken[1][channel] = bad;
                assert_eq!(max_abs_diff(&good, &broken, 3), f32::INFINITY, "{bad} in channel {channel}");
                assert_eq!(max_abs_diff(&broken, &good, 4), f32::INFINITY, "{bad} in channel {channel}");
                assert_eq!(max_abs_diff(&broken, &broken, 4), f32::INFINITY, "{bad} in both, channel {channel}");
            }
        }
        assert_eq!(max_abs_diff(&good, &good[..3], 4), f32::INFINITY);
    }

    #[test]
    fn srgb8_errors_are_output_level_differences() {
        // 0.5 linear encodes to 0.7354 → level 188 (187.52 rounds up); 0.25 to 0.5371 → 137 (136.96);
        // the dark end is steep: 0.002 linear is level 7 (12.92 · 0.002 · 255 = 6.59).
        let e = |g: f64, t: f64| pixel_error_in(DVec3::splat(g), DVec3::splat(t), Levels::Srgb8) * 255.0;
        assert_eq!(e(0.5, 0.5), 0.0);
        assert_eq!(e(0.5, 0.25), 51.0);
        assert_eq!(e(0.002, 0.0), 7.0);
        // Above 1 both saturate to level 255, as the PNG would.
        assert_eq!(e(1.5, 1.0), 0.0);
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(pixel_error_in(DVec3::new(0.5, bad, 0.5), DVec3::splat(0.5), Levels::Srgb8), f64::INFINITY);
            assert_eq!(pixel_error_in(DVec3::splat(0.5), DVec3::new(bad, 0.5, 0.5), Levels::Srgb8), f64::INFINITY);
        }
        let truth = TruthImage { width: 2, height: 1, pixels: vec![Some(DVec3::splat(0.5)), Some(DVec3::splat(0.002))] };
        let s = compare_in(&[[0.5, 0.5, 0.5, 1.0], [0.0, 0.0, 0.0, 1.0]], &truth, DVec3::ONE, Levels::Srgb8);
        assert!((s.max - 7.0 / 255.0).abs() < 1e-15 && s.within_2_255 == 0.5, "{s:?}");
    }

    #[test]
    fn percentile_is_the_rank_below() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 0.5), 3.0);
        assert_eq!(percentile(&v, 0.99), 4.0);
        assert_eq!(percentile(&v, 1.0), 4.0);
        assert!(percentile(&[], 0.5).is_nan());
    }
}
