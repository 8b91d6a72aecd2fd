//! Comparing two rendered images pixel by pixel.

/// The largest absolute difference between `a` and `b` over each pixel's first `channels` channels
/// (3: colour only; 4: alpha too).
pub fn max_abs_diff(a: &[[f32; 4]], b: &[[f32; 4]], channels: usize) -> f32 {
    a.iter().zip(b).map(|(a, b)| (0..channels).map(|c| (a[c] - b[c]).abs()).fold(0.0f32, f32::max)).fold(0.0, f32::max)
}
