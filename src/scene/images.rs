//! Decoding an image a scene embeds or names (for textures), with limits checked from the header
//! before any pixel is decoded: a small file declaring 100000 × 100000 pixels (a decompression
//! bomb) is refused without allocating its pixels.

use image::{DynamicImage, ImageReader};
use std::io::Cursor;

/// What a decoded image may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Largest width and height, in pixels.
    pub max_side: u32,
    /// Largest number of bytes the decoder may allocate (the decoded pixels and its buffers).
    pub max_bytes: u64,
}

impl Default for DecodeLimits {
    /// 16384² (the largest texture side Vulkan devices commonly allow) and 1 GiB (16384² RGBA8).
    fn default() -> Self {
        DecodeLimits { max_side: 16384, max_bytes: 1 << 30 }
    }
}

/// The width and height an image's header declares, read without decoding a pixel (what the
/// texture budget is checked against before anything is decoded).
pub fn dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    let reader = ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| format!("cannot read the image: {e}"))?;
    if reader.format().is_none() {
        return Err("not an image in a supported format (PNG, JPEG, EXR)".into());
    }
    reader.into_dimensions().map_err(|e| format!("cannot read the image's header: {}", one_line(&e.to_string())))
}

/// A decoder's message on one line (some span several): lines joined with "; ".
pub(crate) fn one_line(message: &str) -> String {
    message.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

/// Decodes a PNG, JPEG or EXR (the formats the `image` crate is built with here), guessing the format from
/// the bytes. The error is one line naming the rule broken, never the bytes.
pub fn decode(bytes: &[u8], limits: DecodeLimits) -> Result<DynamicImage, String> {
    let mut reader =
        ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| format!("cannot read the image: {e}"))?;
    if reader.format().is_none() {
        return Err("not an image in a supported format (PNG, JPEG, EXR)".into());
    }
    let mut l = image::Limits::default();
    l.max_image_width = Some(limits.max_side);
    l.max_image_height = Some(limits.max_side);
    l.max_alloc = Some(limits.max_bytes);
    reader.limits(l);
    reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => {
            format!("the image is larger than allowed ({0} × {0} pixels, {1} bytes decoded)", limits.max_side, limits.max_bytes)
        }
        e => format!("cannot decode the image: {}", one_line(&e.to_string())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG of `width` × `height` grey pixels, or its header alone with a forged size.
    fn png(width: u32, height: u32) -> Vec<u8> {
        let mut out = Vec::new();
        let img = image::GrayImage::from_pixel(width, height, image::Luma([128]));
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
        out
    }

    /// Rewrites the IHDR's width and height (and its CRC), leaving the tiny pixel data as it is.
    fn forge_size(mut png: Vec<u8>, width: u32, height: u32) -> Vec<u8> {
        // Signature (8), IHDR length (4), "IHDR" (4), then width, height at 16..24; CRC over 12..29.
        png[16..20].copy_from_slice(&width.to_be_bytes());
        png[20..24].copy_from_slice(&height.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        png
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }

    #[test]
    fn decodes_within_the_limits() {
        let img = decode(&png(8, 4), DecodeLimits::default()).unwrap();
        assert_eq!((img.width(), img.height()), (8, 4));
    }

    #[test]
    fn a_decompression_bomb_is_refused_from_its_header() {
        // 100000² grey pixels would be 10 GB decoded; the file is under 100 bytes.
        let bomb = forge_size(png(1, 1), 100_000, 100_000);
        assert!(bomb.len() < 100);
        let err = decode(&bomb, DecodeLimits::default()).unwrap_err();
        assert!(err.contains("larger than allowed") && !err.contains('\n'), "{err}");
        // Within the side limit but over the byte limit: 4096² grey = 16 MiB > 1 MiB.
        let err = decode(&png(4096, 4096), DecodeLimits { max_side: 16384, max_bytes: 1 << 20 }).unwrap_err();
        assert!(err.contains("larger than allowed"), "{err}");
        let err = decode(&png(64, 8), DecodeLimits { max_side: 32, max_bytes: 1 << 30 }).unwrap_err();
        assert!(err.contains("larger than allowed"), "{err}");
    }

    #[test]
    fn dimensions_come_from_the_header_alone() {
        // The forged header declares 100000² and has one pixel's data: no decoder could fill it.
        assert_eq!(dimensions(&forge_size(png(1, 1), 100_000, 30_000)), Ok((100_000, 30_000)));
        assert_eq!(dimensions(&png(8, 4)), Ok((8, 4)));
        assert!(dimensions(b"not an image").is_err());
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(decode(b"not an image", DecodeLimits::default()).unwrap_err().contains("supported format"));
        let mut cut = png(8, 8);
        cut.truncate(cut.len() / 2);
        assert!(decode(&cut, DecodeLimits::default()).is_err());
    }
}
