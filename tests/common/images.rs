//! Comparing two renders of the same frame as the 8-bit images a user gets.

/// The largest difference of two 8-bit sRGB encodings of the same frame, in codes.
pub fn max_code_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> u8 {
    use illume::output::{to_rgb8, Transfer};
    let (a, b) = (to_rgb8(a, Transfer::Srgb), to_rgb8(b, Transfer::Srgb));
    assert_eq!(a.len(), b.len());
    a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}
