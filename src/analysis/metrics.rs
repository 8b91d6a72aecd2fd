//! Error of a GPU image against the truth, over the pixels the analytic surfaces cover.
//!
//! Per pixel the error is the largest absolute channel difference in linear values (so "2/255" means
//! what it means for an 8-bit linear image). Pixels the truth does not cover are left out (the
//! silhouette of a tessellated mesh is measured by coverage, not by colour).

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

/// Compares `gpu` (linear RGBA, row-major) with `truth` over the truth's covered pixels. `background`
/// is what the GPU writes where it has no geometry (to count missed pixels).
pub fn compare(gpu: &[[f32; 4]], truth: &TruthImage, background: DVec3) -> ErrorStats {
    let mut errors = Vec::with_capacity(gpu.len());
    let mut s = ErrorStats::default();
    let mut peak_index = None;
    for (i, (g, t)) in gpu.iter().zip(&truth.pixels).enumerate() {
        let Some(t) = t else { continue };
        let g3 = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        if g3 == background.as_vec3().as_dvec3() {
            s.missed += 1;
        }
        let e = (g3 - *t).abs().max_element();
        errors.push(if e.is_finite() { e } else { f64::INFINITY });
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
    if errors.is_empty() {
        return s;
    }
    s.rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    s.within_2_255 = errors.iter().filter(|&&e| e <= 2.0 / 255.0).count() as f64 / errors.len() as f64;
    errors.sort_by(f64::total_cmp);
    let q = |f: f64| errors[((errors.len() as f64 * f) as usize).min(errors.len() - 1)];
    s.max = *errors.last().unwrap_or(&0.0);
    s.p99 = q(0.99);
    s.p999 = q(0.999);
    s
}

/// Whether any pixel is NaN or infinite.
pub fn has_non_finite(pixels: &[[f32; 4]]) -> bool {
    pixels.iter().any(|p| p.iter().any(|c| !c.is_finite()))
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
}
