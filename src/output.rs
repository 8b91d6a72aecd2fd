//! Image output: 8-bit PNG (sRGB-encoded by default, or linear) and float32 linear EXR. No tone
//! mapping: PNG values are clamped to [0, 1]. Files are written to a temporary file in the target
//! directory and renamed into place, so a failed write never leaves a half-written image.

use crate::error::{Error, Result};
use std::path::Path;

/// The transfer function applied before 8-bit quantisation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Transfer {
    /// IEC 61966-2-1 sRGB encoding.
    #[default]
    Srgb,
    /// Linear values, quantised directly.
    Linear,
}

impl crate::options::Named for Transfer {
    const ALL: &'static [Self] = &[Transfer::Srgb, Transfer::Linear];
    fn name(self) -> &'static str {
        match self {
            Transfer::Srgb => "srgb",
            Transfer::Linear => "linear",
        }
    }
    fn help(self) -> &'static str {
        match self {
            Transfer::Srgb => "IEC 61966-2-1 sRGB encoding",
            Transfer::Linear => "linear values, quantised directly",
        }
    }
}

/// The sRGB encoding (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// Quantises linear RGBA to 8-bit RGB (NaN maps to 0).
pub fn to_rgb8(pixels: &[[f32; 4]], transfer: Transfer) -> Vec<u8> {
    pixels
        .iter()
        .flat_map(|p| p[..3].iter().copied())
        .map(|v| {
            let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
            let e = match transfer {
                Transfer::Srgb => srgb_encode(v),
                Transfer::Linear => v,
            };
            (e * 255.0 + 0.5).floor() as u8
        })
        .collect()
}

/// The output format, from the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Exr,
}

pub fn format_of(path: &Path) -> Result<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(Format::Png),
        Some("exr") => Ok(Format::Exr),
        _ => Err(Error::Output { path: path.into(), message: "unknown output format (use .png or .exr)".into() }),
    }
}

/// Writes the image atomically (temporary file in the same directory, then rename).
pub fn write(path: &Path, width: u32, height: u32, pixels: &[[f32; 4]], transfer: Transfer) -> Result<()> {
    let format = format_of(path)?;
    let err = |message: String| Error::Output { path: path.into(), message };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".illume-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| err(format!("cannot create a file in {}: {e}", dir.display())))?;
    let encoded = match format {
        Format::Png => image::RgbImage::from_raw(width, height, to_rgb8(pixels, transfer)).map(image::DynamicImage::ImageRgb8),
        Format::Exr => {
            let data: Vec<f32> = pixels.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
            image::Rgb32FImage::from_raw(width, height, data).map(image::DynamicImage::ImageRgb32F)
        }
    }
    .ok_or_else(|| err("pixel count does not match the image size".into()))?;
    let image_format = match format {
        Format::Png => image::ImageFormat::Png,
        Format::Exr => image::ImageFormat::OpenExr,
    };
    {
        let mut w = std::io::BufWriter::new(tmp.as_file());
        encoded.write_to(&mut w, image_format).map_err(|e| err(format!("encoding failed: {e}")))?;
        std::io::Write::flush(&mut w).map_err(|e| err(format!("write failed: {e}")))?;
    }
    // tempfile creates its file readable by the owner only; an image is an ordinary file (rw-r--r--).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(|e| err(format!("cannot set permissions: {e}")))?;
    }
    tmp.persist(path).map_err(|e| err(format!("cannot move the finished image into place: {}", e.error)))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn srgb_matches_the_standard_at_known_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // 0.5 linear is 0.7354 in sRGB (IEC 61966-2-1).
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-5);
        assert_eq!(to_rgb8(&[[2.0, -1.0, f32::NAN, 1.0]], Transfer::Linear), vec![255, 0, 0]);
    }
}
