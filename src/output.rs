//! Image output: 8-bit PNG (sRGB-encoded by default, or linear) and float32 linear EXR. No tone
//! mapping: PNG values are clamped to [0, 1]. Also the one write policy every file illume writes
//! follows — images, AOVs, reports, CSVs, traces, the pipeline cache ([`write_bytes`], [`stage`]).
//!
//! The output policy (docs/robustness.md): the file is written into a temporary file beside the
//! target (`.illume-<pid>-<random>.tmp`) and renamed into place, so a failed write never leaves a
//! half-written file. What is already at the target is replaced only if it is a regular file the
//! user could open for writing ([`Replace::Writable`]), or also when it is read-only, someone
//! else's or a symbolic link with [`Replace::Force`]; never when it is one of the inputs, a
//! directory, a device or a FIFO. A new file gets the mode the process umask gives; a replaced
//! file keeps its mode. Temporaries of this process are removed by [`remove_temporaries`] (the
//! command line calls it on SIGINT/SIGTERM); those a killed process left behind are removed by the
//! next write into the same folder once their process is gone.

use crate::error::{shown, Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// One channel quantised to 8 bits by the formula (NaN maps to 0): the definition the table in
/// [`to_rgb8`] reproduces exactly.
pub fn quantise(v: f32, transfer: Transfer) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let e = match transfer {
        Transfer::Srgb => srgb_encode(v),
        Transfer::Linear => v,
    };
    (e * 255.0 + 0.5).floor() as u8
}

/// For each code k in 1..=255, the smallest f32 in [0, 1] that [`quantise`] maps to k or more:
/// found by bisection over the bit patterns of non-negative floats, which order as the floats do.
/// [`quantise`] is non-decreasing, so a value's code is the number of thresholds at or below it.
fn thresholds(transfer: Transfer) -> [f32; 255] {
    std::array::from_fn(|i| {
        let k = i as u8 + 1;
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if quantise(f32::from_bits(mid), transfer) >= k {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        f32::from_bits(lo)
    })
}

/// Quantises linear RGBA to 8-bit RGB, exactly as [`quantise`] does, by a binary search in a
/// 255-entry table of thresholds instead of a `powf` per channel (several times faster, off the
/// batch's hot path).
pub fn to_rgb8(pixels: &[[f32; 4]], transfer: Transfer) -> Vec<u8> {
    static SRGB: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    static LINEAR: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    let table = match transfer {
        Transfer::Srgb => SRGB.get_or_init(|| thresholds(Transfer::Srgb)),
        Transfer::Linear => LINEAR.get_or_init(|| thresholds(Transfer::Linear)),
    };
    // NaN compares false with every threshold, so it maps to 0, as in `quantise`.
    pixels.iter().flat_map(|p| p[..3].iter().map(|&v| table.partition_point(|&t| t <= v) as u8)).collect()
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

/// What may be at the output path already.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Replace {
    /// Nothing, or a regular file this user could open for writing. The default.
    #[default]
    Writable,
    /// Also a regular file the user could not write (read-only, another user's, in a folder the
    /// user may write) and a symbolic link (the link itself is replaced, nothing is written
    /// through it). Never an input, a directory, a device or a FIFO.
    Force,
}

/// How hard the PNG encoder compresses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PngCompression {
    /// Fastest, larger files: the batch default.
    Fast,
    /// The PNG encoder's default: the single-render default.
    #[default]
    Default,
    /// Smallest files, slowest.
    Best,
}

impl crate::options::Named for PngCompression {
    const ALL: &'static [Self] = &[PngCompression::Fast, PngCompression::Default, PngCompression::Best];
    fn name(self) -> &'static str {
        match self {
            PngCompression::Fast => "fast",
            PngCompression::Default => "default",
            PngCompression::Best => "best",
        }
    }
    fn help(self) -> &'static str {
        match self {
            PngCompression::Fast => "fastest encoding, larger files",
            PngCompression::Default => "the encoder's default",
            PngCompression::Best => "smallest files, slowest encoding",
        }
    }
}

/// How EXR files (colour images and AOVs) are compressed: every choice is lossless, so a file
/// decodes to the same samples whatever it is. [`ExrCompression::Zip`] is the default: on a typical
/// AOV set it gives the smallest files at an encode time close to RLE's (docs/batch.md has the
/// measurements).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ExrCompression {
    /// Samples stored as they are: the largest files, the least work.
    None,
    /// Run-length encoding in 64×64 tiles (the exr crate's "fast lossless").
    Rle,
    /// zlib over one scan line at a time (OpenEXR's ZIPS).
    Zips,
    /// zlib over blocks of 16 scan lines (OpenEXR's ZIP).
    #[default]
    Zip,
    /// Wavelet and Huffman coding over blocks of 32 scan lines (OpenEXR's PIZ).
    Piz,
}

impl crate::options::Named for ExrCompression {
    const ALL: &'static [Self] =
        &[ExrCompression::None, ExrCompression::Rle, ExrCompression::Zips, ExrCompression::Zip, ExrCompression::Piz];
    fn name(self) -> &'static str {
        match self {
            ExrCompression::None => "none",
            ExrCompression::Rle => "rle",
            ExrCompression::Zips => "zips",
            ExrCompression::Zip => "zip",
            ExrCompression::Piz => "piz",
        }
    }
    fn help(self) -> &'static str {
        match self {
            ExrCompression::None => "uncompressed: largest files",
            ExrCompression::Rle => "run-length, 64×64 tiles: fast, larger files",
            ExrCompression::Zips => "zlib per scan line",
            ExrCompression::Zip => "zlib per 16 scan lines: small files (the default)",
            ExrCompression::Piz => "wavelet + Huffman per 32 scan lines",
        }
    }
}

impl ExrCompression {
    /// The exr crate's encoding of this choice: scan lines (RLE: 64×64 tiles), written top to
    /// bottom — blocks compressed in parallel still go into the file in that order, so that the
    /// same image gives the same bytes every time (the crate's own "unspecified" order writes them
    /// as they finish).
    pub fn encoding(self) -> exr::prelude::Encoding {
        use exr::prelude::{Blocks, Compression, Encoding, LineOrder, Vec2};
        let compression = match self {
            ExrCompression::None => Compression::Uncompressed,
            ExrCompression::Rle => {
                return Encoding {
                    compression: Compression::RLE,
                    blocks: Blocks::Tiles(Vec2(64, 64)),
                    line_order: LineOrder::Increasing,
                }
            }
            ExrCompression::Zips => Compression::ZIP1,
            ExrCompression::Zip => Compression::ZIP16,
            ExrCompression::Piz => Compression::PIZ,
        };
        Encoding { compression, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing }
    }
}

/// What a write may replace: the policy of every file illume writes, whatever its format.
#[derive(Clone, Copy, Debug, Default)]
pub struct Policy<'a> {
    pub replace: Replace,
    /// Files that are never replaced, whatever `replace` says: what the run reads (the scene, the
    /// manifest).
    pub inputs: &'a [&'a Path],
    /// The run's other outputs, never replaced by this one (a batch's images, for its trace): compared
    /// by device and inode where they exist, else as the files they will be.
    pub outputs: &'a [&'a Path],
}

/// How [`write_with`] writes and what it may replace at the output path.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriteOptions<'a> {
    pub replace: Replace,
    /// Files that are never replaced, whatever `replace` says (the scene that was rendered).
    pub inputs: &'a [&'a Path],
    pub png: PngCompression,
    pub exr: ExrCompression,
    /// EV: linear values are multiplied by 2^exposure before encoding, in every format (0, the
    /// default, leaves them untouched).
    pub exposure: f64,
}

impl<'a> WriteOptions<'a> {
    /// The write policy of these options (an image's inputs, nothing else).
    pub fn policy(&self) -> Policy<'a> {
        Policy { replace: self.replace, inputs: self.inputs, outputs: &[] }
    }
}

/// `pixels` with their colour multiplied by 2^`exposure` (alpha kept); the pixels themselves, not
/// a copy, at exposure 0. A whole number of stops is a power of two, so it scales exactly (short
/// of f32 overflow or subnormals).
pub fn expose(pixels: &[[f32; 4]], exposure: f64) -> std::borrow::Cow<'_, [[f32; 4]]> {
    if exposure == 0.0 {
        return pixels.into();
    }
    let scale = exposure.exp2() as f32;
    pixels.iter().map(|&[r, g, b, a]| [r * scale, g * scale, b * scale, a]).collect::<Vec<_>>().into()
}

/// The start of every temporary file's name: `.illume-<pid>-<random>.tmp`.
pub const TEMP_PREFIX: &str = ".illume-";
const TEMP_SUFFIX: &str = ".tmp";
/// A temporary whose process id is alive is still taken as stale when it has not changed for this
/// long (its id has been reused by another process).
const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// The temporaries this process is writing, for [`remove_temporaries`].
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files this process is writing (call it from a signal-handling thread
/// before the process ends; it is not async-signal-safe). An image already renamed into place stays.
/// The registry stays locked afterwards, so no thread makes a temporary between this and the end
/// of the process.
pub fn remove_temporaries() {
    let pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    for path in pending.iter() {
        let _ = std::fs::remove_file(path);
    }
    std::mem::forget(pending);
}

fn kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a plain file"
    }
}

/// Checks an image's output path: its format from the extension, then [`check_path`] (before
/// rendering, so a refused target costs nothing; [`write_with`] checks again).
pub fn check_target(path: &Path, options: &WriteOptions<'_>) -> Result<()> {
    format_of(path)?;
    check_path(path, &options.policy())
}

/// The folder a file at `path` goes in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// What `path` names, to tell whether another path names the same file: its device and inode where
/// it exists (through links), else its name in its folder (links in the folder resolved).
enum Identity<'p> {
    Inode(u64, u64),
    Name(&'p std::ffi::OsStr, Option<PathBuf>),
}

impl<'p> Identity<'p> {
    fn of(path: &'p Path) -> Self {
        use std::os::unix::fs::MetadataExt;
        match std::fs::metadata(path) {
            Ok(m) => Identity::Inode(m.dev(), m.ino()),
            Err(_) => Identity::Name(path.file_name().unwrap_or_default(), None),
        }
    }

    /// Whether `other` is this file: one stat for an existing file; for one not written yet, a
    /// name compared first, and the folders resolved only when the names agree (a batch has many).
    fn is(&mut self, other: &Path) -> bool {
        use std::os::unix::fs::MetadataExt;
        match self {
            Identity::Inode(dev, ino) => std::fs::metadata(other).is_ok_and(|m| (m.dev(), m.ino()) == (*dev, *ino)),
            Identity::Name(name, folder) => {
                if name.is_empty() || other.file_name() != Some(*name) || std::fs::symlink_metadata(other).is_ok() {
                    return false;
                }
                let resolve = |p: &Path| std::fs::canonicalize(folder_of(p)).ok();
                folder.is_some() && *folder == resolve(other)
            }
        }
    }
}

/// Checks what is at `path`, and its folder, against `policy`: any file illume writes, of any
/// format. Call it before the work that produces the file, so that a refused target costs nothing;
/// [`stage`] checks again at write time.
pub fn check_path(path: &Path, policy: &Policy<'_>) -> Result<()> {
    let err = |message: String| Error::Output { path: path.into(), message };
    let dir = folder_of(path);
    match std::fs::metadata(dir) {
        Ok(d) if d.is_dir() => {}
        Ok(_) => return Err(err(format!("{} is not a folder", shown(dir)))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(err(format!("the folder {} does not exist", shown(dir))))
        }
        Err(e) => return Err(err(format!("cannot inspect the folder {}: {e}", shown(dir)))),
    }
    // Through a link too: never the scene, also not by way of a link to it.
    let mut identity = Identity::of(path);
    if let Identity::Name(_, folder) = &mut identity {
        *folder = std::fs::canonicalize(dir).ok();
    }
    for input in policy.inputs {
        if identity.is(input) {
            return Err(err(format!("is the input {}; illume never replaces its input", shown(input))));
        }
    }
    for other in policy.outputs {
        if identity.is(other) {
            return Err(err(format!("is also this run's output {}; each file is written once", shown(other))));
        }
    }
    let meta = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(err(format!("cannot inspect the output path: {e}"))),
    };
    if meta.file_type().is_symlink() {
        if policy.replace == Replace::Force {
            return Ok(());
        }
        return Err(err("is a symbolic link; illume does not write through links (--force replaces the link itself)".into()));
    }
    if !meta.is_file() {
        return Err(err(format!("is {}; illume replaces only regular files", kind(meta.file_type()))));
    }
    if policy.replace == Replace::Writable {
        // access(2) with the effective ids: what open(O_WRONLY) would decide (mode bits, owner,
        // ACLs, a read-only mount), not the mode bits alone.
        use rustix::fs::{accessat, Access, AtFlags, CWD};
        if accessat(CWD, path, Access::WRITE_OK, AtFlags::EACCESS).is_err() {
            return Err(err("exists and this user may not write it (--force replaces it)".into()));
        }
    }
    Ok(())
}

/// Writes the image atomically with the default policy ([`Replace::Writable`], no inputs).
pub fn write(path: &Path, width: u32, height: u32, pixels: &[[f32; 4]], transfer: Transfer) -> Result<()> {
    write_with(path, width, height, pixels, transfer, &WriteOptions::default())
}

/// A writer that keeps the first I/O error, because encoders report a failed write as their own
/// format error (the EXR encoder says "Format error decoding OpenExr" when the disk is full).
struct Recording<W> {
    inner: W,
    error: Option<std::io::Error>,
}

impl<W: Write> Write for Recording<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| {
            self.error.get_or_insert_with(|| std::io::Error::new(e.kind(), e.to_string()));
        })
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| {
            self.error.get_or_insert_with(|| std::io::Error::new(e.kind(), e.to_string()));
        })
    }
}

impl<W: Write + std::io::Seek> std::io::Seek for Recording<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// Encodes the image into `out`; the error names a failed write as such.
fn encode(
    out: impl Write + std::io::Seek,
    width: u32,
    height: u32,
    pixels: &[[f32; 4]],
    transfer: Transfer,
    format: Format,
    options: &WriteOptions<'_>,
) -> Result<(), String> {
    let (png, pixels) = (options.png, &*expose(pixels, options.exposure));
    if pixels.len() != width as usize * height as usize {
        return Err("pixel count does not match the image size".into());
    }
    let mut w = Recording { inner: std::io::BufWriter::new(out), error: None };
    let result = match format {
        Format::Png => {
            use image::codecs::png::{CompressionType, FilterType, PngEncoder};
            let encoded = image::RgbImage::from_raw(width, height, to_rgb8(pixels, transfer))
                .map(image::DynamicImage::ImageRgb8)
                .ok_or("pixel count does not match the image size")?;
            let result = match png {
                PngCompression::Fast | PngCompression::Best => {
                    let (compression, filter) = match png {
                        PngCompression::Fast => (CompressionType::Fast, FilterType::NoFilter),
                        _ => (CompressionType::Best, FilterType::Adaptive),
                    };
                    encoded.write_with_encoder(PngEncoder::new_with_quality(&mut w, compression, filter))
                }
                PngCompression::Default => encoded.write_to(&mut w, image::ImageFormat::Png),
            };
            result.map_err(|e| format!("encoding failed: {e}"))
        }
        Format::Exr => {
            // One unnamed RGB layer, as image viewers expect a colour EXR.
            use exr::prelude::{Image, Layer, LayerAttributes, SpecificChannels, WritableImage};
            let size = (width as usize, height as usize);
            let channels = SpecificChannels::rgb(|p: exr::math::Vec2<usize>| {
                let [r, g, b, _] = pixels[p.1 * size.0 + p.0];
                (r, g, b)
            });
            let layer = Layer::new(size, LayerAttributes::default(), options.exr.encoding(), channels);
            Image::from_layer(layer).write().to_buffered(&mut w).map_err(|e| format!("encoding failed: {e}"))
        }
    };
    let result = result.and_then(|()| w.flush().map_err(|e| format!("write failed: {e}")));
    match (result, w.error.take()) {
        (Err(_), Some(io)) => Err(format!("write failed: {io}")),
        (result, _) => result,
    }
}

/// Removes `.illume-<pid>-*.tmp` files in `dir` that a killed illume left behind: regular files
/// owned by this user whose process is gone (or that have not changed for a day, their id reused).
fn remove_stale(dir: &Path) {
    use std::os::unix::fs::MetadataExt;
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let me = rustix::process::geteuid().as_raw();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else { continue };
        let Ok(meta) = entry.path().symlink_metadata() else { continue };
        if !meta.is_file() || meta.uid() != me || pid == std::process::id() {
            continue;
        }
        let gone = rustix::process::Pid::from_raw(pid as i32)
            .is_none_or(|p| rustix::process::test_kill_process(p) == Err(rustix::io::Errno::SRCH));
        let old = meta.modified().ok().and_then(|m| m.elapsed().ok()).is_some_and(|age| age > STALE_AFTER);
        if gone || old {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Removes what killed runs left in `dir` (their `.illume-<pid>-*.tmp` files), once per folder per
/// process: a batch writes thousands of images into one folder, and calls this for every output
/// folder before it starts, so that a resumed run cleans up even when it has nothing left to write.
pub fn remove_stale_once(dir: &Path) {
    static CLEANED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    let mut cleaned = CLEANED.lock().unwrap_or_else(|e| e.into_inner());
    if !cleaned.iter().any(|d| d == dir) {
        remove_stale(dir);
        cleaned.push(dir.to_path_buf());
    }
}

/// Whether `path` holds a complete image of its format. Images are renamed into place only when
/// finished, so this is a check that the file is one of ours and intact at both ends: the PNG
/// signature and the final IEND chunk; the EXR magic number and a header's worth of bytes; a depth
/// `.npy`'s header and exactly the samples its shape says. Only a
/// regular file is opened, and without waiting (a FIFO swapped in after the check does not block).
pub fn is_complete(path: &Path) -> bool {
    complete_image_size(path).is_some()
}

/// Whether `path` holds a complete image ([`is_complete`]) of `width` × `height` pixels: a
/// resumed run does not keep an image of another size under a job's name.
pub fn is_complete_of_size(path: &Path, width: u32, height: u32) -> bool {
    complete_image_size(path).is_some_and(|size| size == Some((width, height)))
}

/// The complete image at `path` and its size where the header says it (None inside: complete, size
/// unread); None for anything else.
fn complete_image_size(path: &Path) -> Option<Option<(u32, u32)>> {
    use std::io::{Read, Seek, SeekFrom};
    use std::os::unix::fs::OpenOptionsExt;
    // A depth `.npy` beside an image is one of a batch's files too.
    let npy = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let format = if npy { None } else { Some(format_of(path).ok()?) };
    if !std::fs::metadata(path).ok()?.is_file() {
        return None;
    }
    let flags = rustix::fs::OFlags::NONBLOCK.bits() as i32;
    let mut f = std::fs::OpenOptions::new().read(true).custom_flags(flags).open(path).ok()?;
    let meta = f.metadata().ok()?;
    if !meta.is_file() {
        return None;
    }
    let mut head = [0u8; 24];
    let Some(format) = format else {
        // The header, then exactly height × width f32 samples.
        let mut header = Vec::new();
        f.take(4096).read_to_end(&mut header).ok()?;
        let ((h, w), data) = crate::aov::npy_shape(&header)?;
        let whole = meta.len() == data as u64 + u64::from(w) * u64::from(h) * 4;
        return whole.then_some(Some((w, h)));
    };
    match format {
        Format::Png => {
            const IEND: [u8; 12] = [0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xAE, 0x42, 0x60, 0x82];
            let mut tail = [0u8; 12];
            let whole = meta.len() >= 8 + 25 + 12
                && f.read_exact(&mut head).is_ok()
                && head[..8] == *b"\x89PNG\r\n\x1a\n"
                && head[12..16] == *b"IHDR"
                && f.seek(SeekFrom::End(-12)).is_ok()
                && f.read_exact(&mut tail).is_ok()
                && tail == IEND;
            let word = |i: usize| u32::from_be_bytes([head[i], head[i + 1], head[i + 2], head[i + 3]]);
            whole.then(|| Some((word(16), word(20))))
        }
        Format::Exr => {
            if meta.len() <= 64 || f.read_exact(&mut head[..8]).is_err() || head[..4] != [0x76, 0x2f, 0x31, 0x01] {
                return None;
            }
            let mut header = Vec::new();
            f.take(64 << 10).read_to_end(&mut header).ok()?;
            Some(exr_data_window(&header))
        }
    }
}

/// The size an EXR header's `dataWindow` (box2i) gives, from the attributes after the version.
fn exr_data_window(mut h: &[u8]) -> Option<(u32, u32)> {
    let cstr = |b: &[u8]| b.iter().position(|&c| c == 0);
    loop {
        let name_end = cstr(h)?;
        if name_end == 0 {
            return None;
        }
        let name = &h[..name_end];
        let rest = &h[name_end + 1..];
        let type_end = cstr(rest)?;
        let rest = &rest[type_end + 1..];
        let size = u32::from_le_bytes(rest.get(..4)?.try_into().ok()?) as usize;
        let value = rest.get(4..4 + size)?;
        if name == b"dataWindow" && size == 16 {
            let int = |i: usize| i32::from_le_bytes(value[i..i + 4].try_into().unwrap_or([0; 4]));
            let (w, h) = (int(8) - int(0) + 1, int(12) - int(4) + 1);
            return (w > 0 && h > 0).then_some((w as u32, h as u32));
        }
        h = &rest[4 + size..];
    }
}

/// The process id in a temporary's name `.illume-<pid>-<random>.tmp`, or None if it is not one.
fn temp_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(TEMP_PREFIX)?.strip_suffix(TEMP_SUFFIX)?;
    let (pid, random) = rest.split_once('-')?;
    (random.len() == 6 && random.chars().all(|c| c.is_ascii_alphanumeric())).then_some(())?;
    pid.parse().ok()
}

/// Deregisters a temporary from [`PENDING`] when the write ends, however it ends.
struct Registered(PathBuf);

impl Drop for Registered {
    fn drop(&mut self) {
        PENDING.lock().unwrap_or_else(|e| e.into_inner()).retain(|p| p != &self.0);
    }
}

/// Writes the image atomically (temporary file in the same directory, then rename), under `options`,
/// encoding straight into the temporary file.
pub fn write_with(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 4]],
    transfer: Transfer,
    options: &WriteOptions<'_>,
) -> Result<()> {
    let format = format_of(path)?;
    write_atomically(path, options, |file| encode(file, width, height, pixels, transfer, format, options))
}

/// Encodes the image for `path`'s format into memory (the batch encodes and writes in two timed steps).
pub fn encode_for(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 4]],
    transfer: Transfer,
    options: &WriteOptions<'_>,
) -> Result<Vec<u8>> {
    let format = format_of(path)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    encode(&mut bytes, width, height, pixels, transfer, format, options)
        .map_err(|message| Error::Output { path: path.into(), message })?;
    Ok(bytes.into_inner())
}

/// Writes encoded bytes atomically under `options` (as [`write_with`] writes).
pub fn write_encoded(path: &Path, bytes: &[u8], options: &WriteOptions<'_>) -> Result<()> {
    write_bytes(path, bytes, &options.policy())
}

/// Writes `bytes` to `path` under `policy`: checked, into a temporary beside it, renamed into place.
/// The one way illume writes a file that is not an image (reports, CSVs, traces).
pub fn write_bytes(path: &Path, bytes: &[u8], policy: &Policy<'_>) -> Result<()> {
    stage_bytes(path, bytes, policy)?.commit()
}

/// [`stage`] with `bytes` as the content.
pub fn stage_bytes(path: &Path, bytes: &[u8], policy: &Policy<'_>) -> Result<Staged> {
    stage(path, policy, |mut file| file.write_all(bytes).and_then(|()| file.flush()).map_err(|e| format!("write failed: {e}")))
}

/// The policy and the temporary-then-rename around `fill`, which writes the image into the file.
fn write_atomically(
    path: &Path,
    options: &WriteOptions<'_>,
    fill: impl FnOnce(&std::fs::File) -> Result<(), String>,
) -> Result<()> {
    stage(path, &options.policy(), fill)?.commit()
}

/// A file written in full under the policy, waiting in its temporary beside the target to be renamed
/// into place ([`Staged::commit`], or [`commit_all`] for the files of one job together). Dropped
/// uncommitted, the temporary is removed and whatever was at the target stays.
pub struct Staged {
    path: PathBuf,
    tmp: tempfile::NamedTempFile,
    /// Whether something was at the target when the file was staged (a replaced file is never
    /// removed on a failure).
    existed: bool,
    _registered: Registered,
}

/// Writes a file under `policy` into a temporary beside `path`, through `fill`, and keeps it there:
/// checked ([`check_path`]) first, with the mode a new file gets (0666 less the umask) or the mode of
/// the file it will replace.
pub fn stage(path: &Path, policy: &Policy<'_>, fill: impl FnOnce(&std::fs::File) -> Result<(), String>) -> Result<Staged> {
    use std::os::unix::fs::PermissionsExt;
    check_path(path, policy)?;
    let err = |message: String| Error::Output { path: path.into(), message };
    let dir = folder_of(path);
    remove_stale_once(dir);
    let present = std::fs::symlink_metadata(path).ok();
    // The mode a replaced regular file has now; a new file gets 0666 less the umask, as any
    // program's output does.
    let existing = present.as_ref().filter(|m| m.is_file()).map(|m| m.permissions());
    let prefix = format!("{TEMP_PREFIX}{}-", std::process::id());
    // Made and registered under the lock, so a signal-handling thread either finds it registered
    // or runs before it exists: never a temporary it does not know of.
    let mut pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(TEMP_SUFFIX)
        .rand_bytes(6)
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
        .map_err(|e| err(format!("cannot create a file in {}: {e}", shown(dir))))?;
    pending.push(tmp.path().to_owned());
    drop(pending);
    let registered = Registered(tmp.path().to_owned());
    fill(tmp.as_file()).map_err(err)?;
    if let Some(mode) = existing {
        tmp.as_file().set_permissions(mode).map_err(|e| err(format!("cannot keep the existing file's mode: {e}")))?;
    }
    Ok(Staged { path: path.to_owned(), tmp, existed: present.is_some(), _registered: registered })
}

impl Staged {
    /// The file's final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the file into place.
    pub fn commit(self) -> Result<()> {
        // Renamed under the lock, so a signal-handling thread either removes the temporary before
        // the rename or finds it gone after: never a removed finished file.
        let pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
        let persisted = self.tmp.persist(&self.path);
        drop(pending);
        persisted.map(drop).map_err(|e| Error::Output {
            path: self.path.clone(),
            message: format!("cannot move the finished file into place: {}", e.error),
        })
    }
}

/// Renames the files of one job into place together, once all of them are written: a job whose
/// file failed to write commits none, so what was at its paths stays. Should a rename fail, the
/// files this call already put where nothing was before are removed again (a replaced file cannot
/// be had back: it keeps the new content) and the rest are not committed.
pub fn commit_all(staged: Vec<Staged>) -> Result<()> {
    let mut placed: Vec<(PathBuf, bool)> = Vec::new();
    for file in staged {
        let (path, existed) = (file.path.clone(), file.existed);
        if let Err(e) = file.commit() {
            for (path, existed) in placed {
                if !existed {
                    let _ = std::fs::remove_file(path);
                }
            }
            return Err(e);
        }
        placed.push((path, existed));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quantisation_table_is_the_formula() {
        for transfer in [Transfer::Srgb, Transfer::Linear] {
            let table = thresholds(transfer);
            // Every threshold and the floats around it, a dense sweep of [0, 1], and the edges.
            let mut values: Vec<f32> =
                table.iter().flat_map(|t| (0..9).map(move |d| f32::from_bits((t.to_bits() + d).saturating_sub(4)))).collect();
            values.extend((0..=200_000).map(|i| i as f32 / 200_000.0));
            values.extend([-1.0, -0.0, 1.5, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, f32::MIN_POSITIVE, 1e-30]);
            let pixels: Vec<[f32; 4]> = values.iter().map(|&v| [v, v, v, 1.0]).collect();
            let fast = to_rgb8(&pixels, transfer);
            for (i, &v) in values.iter().enumerate() {
                assert_eq!(fast[3 * i], quantise(v, transfer), "{transfer:?} {v:e}");
            }
        }
    }

    #[test]
    fn a_truncated_image_is_not_complete() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        write(&path, 4, 2, &[[0.5, 0.2, 0.1, 1.0]; 8], Transfer::Srgb).unwrap();
        assert!(is_complete(&path));
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
        assert!(!is_complete(&path));
        assert!(!is_complete(&dir.path().join("missing.png")));
        let exr = dir.path().join("a.exr");
        write(&exr, 4, 2, &[[0.5, 0.2, 0.1, 1.0]; 8], Transfer::Linear).unwrap();
        assert!(is_complete(&exr));
    }

    #[test]
    fn a_complete_image_of_another_size_is_not_the_jobs() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["a.png", "a.exr"] {
            let path = dir.path().join(name);
            let transfer = if name.ends_with("png") { Transfer::Srgb } else { Transfer::Linear };
            write(&path, 4, 2, &[[0.5, 0.2, 0.1, 1.0]; 8], transfer).unwrap();
            assert!(is_complete_of_size(&path, 4, 2), "{name}");
            assert!(!is_complete_of_size(&path, 2, 4), "{name}");
            assert!(!is_complete_of_size(&path, 4, 3), "{name}");
        }
    }

    #[test]
    fn a_fifo_at_the_path_is_not_complete_and_does_not_block() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("a.png");
        rustix::fs::mknodat(rustix::fs::CWD, &fifo, rustix::fs::FileType::Fifo, rustix::fs::Mode::from_raw_mode(0o644), 0)
            .unwrap();
        let (send, receive) = std::sync::mpsc::channel();
        let path = fifo.clone();
        std::thread::spawn(move || {
            let _ = send.send(is_complete(&path));
        });
        let complete = receive.recv_timeout(std::time::Duration::from_secs(10)).expect("is_complete blocked on a FIFO");
        assert!(!complete);
    }

    #[test]
    fn every_png_compression_writes_the_same_pixels() {
        let dir = tempfile::tempdir().unwrap();
        let pixels: Vec<[f32; 4]> = (0..64).map(|i| [i as f32 / 64.0, 0.5, 1.0 - i as f32 / 64.0, 1.0]).collect();
        let mut decoded = Vec::new();
        for png in [PngCompression::Fast, PngCompression::Default, PngCompression::Best] {
            let path = dir.path().join(format!("{png:?}.png"));
            write_with(&path, 8, 8, &pixels, Transfer::Srgb, &WriteOptions { png, ..Default::default() }).unwrap();
            decoded.push(image::open(&path).unwrap().to_rgb8().into_raw());
        }
        assert!(decoded.windows(2).all(|w| w[0] == w[1]));
        assert_eq!(decoded[0], to_rgb8(&pixels, Transfer::Srgb));
    }
    #[test]
    fn srgb_matches_the_standard_at_known_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // 0.5 linear is 0.7354 in sRGB (IEC 61966-2-1).
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-5);
        assert_eq!(to_rgb8(&[[2.0, -1.0, f32::NAN, 1.0]], Transfer::Linear), vec![255, 0, 0]);
    }

    /// A disk that is full after `room` bytes.
    struct Full {
        room: usize,
        at: u64,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.room {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            self.room -= buf.len();
            self.at += buf.len() as u64;
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl std::io::Seek for Full {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            if let std::io::SeekFrom::Start(p) = pos {
                self.at = p;
            }
            Ok(self.at)
        }
    }

    #[test]
    fn a_full_disk_is_named_as_such() {
        // Noise, so that neither encoder compresses it into the room left.
        let pixels: Vec<[f32; 4]> = (0..256 * 256u32).map(|i| [(i.wrapping_mul(2_654_435_761) >> 8) as f32 / 1.6e7; 4]).collect();
        for format in [Format::Exr, Format::Png] {
            let err = encode(Full { room: 4096, at: 0 }, 256, 256, &pixels, Transfer::Srgb, format, &WriteOptions::default())
                .unwrap_err();
            assert!(err.contains("write failed") && err.contains("No space left on device"), "{format:?}: {err}");
        }
        assert!(encode(
            std::io::Cursor::new(Vec::new()),
            256,
            256,
            &pixels,
            Transfer::Srgb,
            Format::Exr,
            &WriteOptions::default()
        )
        .is_ok());
    }

    #[test]
    fn exposure_scales_linear_values_by_a_power_of_two_before_encoding() {
        let pixels: Vec<[f32; 4]> = (0..64u32).map(|i| [i as f32 / 37.0, 1e-30 * i as f32, 0.3 + i as f32, 0.5]).collect();
        assert!(matches!(expose(&pixels, 0.0), std::borrow::Cow::Borrowed(_)));
        let doubled = expose(&pixels, 1.0);
        for (d, p) in doubled.iter().zip(&pixels) {
            assert_eq!(d.map(f32::to_bits), [2.0 * p[0], 2.0 * p[1], 2.0 * p[2], p[3]].map(f32::to_bits));
        }
        // Through the files: EXR values exactly doubled; a PNG of the doubled pixels at −1 EV is the
        // PNG of the pixels.
        let dir = tempfile::tempdir().unwrap();
        let read_exr = |name: &str, exposure: f64| {
            let path = dir.path().join(name);
            write_with(&path, 8, 8, &pixels, Transfer::Srgb, &WriteOptions { exposure, ..Default::default() }).unwrap();
            image::open(&path).unwrap().into_rgb32f().into_raw()
        };
        let (plain, bright) = (read_exr("plain.exr", 0.0), read_exr("bright.exr", 1.0));
        assert!(plain.iter().zip(&bright).all(|(a, b)| (2.0 * a).to_bits() == b.to_bits()));
        assert!(plain.iter().any(|&v| v > 1.0) && plain.iter().any(|&v| v > 0.0 && v < 1e-20));
        let png = |name: &str, pixels: &[[f32; 4]], exposure: f64| {
            let path = dir.path().join(name);
            write_with(&path, 8, 8, pixels, Transfer::Srgb, &WriteOptions { exposure, ..Default::default() }).unwrap();
            image::open(&path).unwrap().into_rgb8().into_raw()
        };
        assert_eq!(png("a.png", &pixels, 0.0), png("b.png", &doubled, -1.0));
        assert_ne!(png("a.png", &pixels, 0.0), png("c.png", &pixels, 1.0));
    }

    #[test]
    fn temporaries_are_recognised_by_name() {
        assert_eq!(temp_owner(".illume-1234-aB3xY9.tmp"), Some(1234));
        assert_eq!(temp_owner(".illume-1234-aB3xY9.png"), None);
        assert_eq!(temp_owner(".illume-aB3xY9.tmp"), None, "no pid");
        assert_eq!(temp_owner("illume-1234-aB3xY9.tmp"), None);
        assert_eq!(temp_owner(".illume-12x4-aB3xY9.tmp"), None);
    }

    fn pixels(n: usize) -> Vec<[f32; 4]> {
        vec![[0.25, 0.5, 0.75, 1.0]; n]
    }

    #[test]
    fn refuses_links_inputs_and_special_files_and_keeps_modes() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let out = d.join("out.png");
        let scene = d.join("scene.png");
        std::fs::write(&scene, b"{\"asset\":{}}").unwrap();
        // The input itself, by name or through a link: never, even with Force.
        let inputs = [scene.as_path()];
        for replace in [Replace::Writable, Replace::Force] {
            let options = WriteOptions { replace, inputs: &inputs, ..Default::default() };
            let e = write_with(&scene, 2, 2, &pixels(4), Transfer::Srgb, &options).unwrap_err().to_string();
            assert!(e.contains("never replaces its input"), "{e}");
        }
        assert_eq!(std::fs::read(&scene).unwrap(), b"{\"asset\":{}}");
        // A symbolic link: refused; with Force the link is replaced, its target untouched.
        let target = d.join("target.png");
        std::fs::write(&target, b"keep").unwrap();
        std::os::unix::fs::symlink(&target, &out).unwrap();
        let e = write(&out, 2, 2, &pixels(4), Transfer::Srgb).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        let force = WriteOptions { replace: Replace::Force, ..Default::default() };
        write_with(&out, 2, 2, &pixels(4), Transfer::Srgb, &force).unwrap();
        assert!(!std::fs::symlink_metadata(&out).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        // A FIFO or a directory: never.
        let fifo = d.join("fifo.png");
        rustix::fs::mknodat(rustix::fs::CWD, &fifo, rustix::fs::FileType::Fifo, rustix::fs::Mode::from_raw_mode(0o600), 0)
            .unwrap();
        std::fs::create_dir(d.join("dir.png")).unwrap();
        for p in [fifo, d.join("dir.png")] {
            let e = write_with(&p, 2, 2, &pixels(4), Transfer::Srgb, &force).unwrap_err().to_string();
            assert!(e.contains("replaces only regular files"), "{e}");
        }
        // An existing file keeps its mode (0600 stays 0600, not widened).
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
        write(&out, 2, 2, &pixels(4), Transfer::Srgb).unwrap();
        assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o777, 0o600);
        let left: Vec<_> = std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name()).collect();
        assert!(!left.iter().any(|n| n.to_string_lossy().starts_with(TEMP_PREFIX)), "{left:?}");
    }

    #[test]
    fn stale_temporaries_of_gone_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // A process that has exited: its id is free (until reused, which a moment later it is not).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = d.join(format!(".illume-{dead}-abc123.tmp"));
        let alive = d.join(format!(".illume-{}-abc123.tmp", std::process::id()));
        let other = d.join(".illume-notes.tmp");
        for p in [&stale, &alive, &other] {
            std::fs::write(p, b"partial").unwrap();
        }
        write(&d.join("out.png"), 2, 2, &pixels(4), Transfer::Srgb).unwrap();
        assert!(!stale.exists(), "a dead process's temporary stays");
        assert!(alive.exists(), "a live process's temporary was removed");
        assert!(other.exists(), "a file that is not illume's was removed");
    }

    #[test]
    fn any_file_follows_the_policy_not_only_images() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let scene = d.join("scene.gltf");
        std::fs::write(&scene, b"{}").unwrap();
        let inputs = [scene.as_path()];
        let policy = Policy { inputs: &inputs, ..Default::default() };
        // A report of any format: written whole, mode 0666 less the umask (the test's umask is
        // read back from a file it makes itself).
        let report = d.join("report.json");
        write_bytes(&report, b"{\"a\": 1}", &policy).unwrap();
        assert_eq!(std::fs::read(&report).unwrap(), b"{\"a\": 1}");
        let probe = d.join("probe");
        std::fs::File::create(&probe).unwrap();
        let umask_mode = std::fs::metadata(&probe).unwrap().permissions().mode() & 0o777;
        assert_eq!(std::fs::metadata(&report).unwrap().permissions().mode() & 0o777, umask_mode);
        // Never the input, also with Force; a link only with Force; never a FIFO.
        for replace in [Replace::Writable, Replace::Force] {
            let e = write_bytes(&scene, b"x", &Policy { replace, ..policy }).unwrap_err().to_string();
            assert!(e.contains("never replaces its input"), "{e}");
        }
        assert_eq!(std::fs::read(&scene).unwrap(), b"{}");
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&report, &link).unwrap();
        assert!(write_bytes(&link, b"x", &policy).unwrap_err().to_string().contains("symbolic link"));
        let fifo = d.join("fifo.csv");
        rustix::fs::mknodat(rustix::fs::CWD, &fifo, rustix::fs::FileType::Fifo, rustix::fs::Mode::from_raw_mode(0o600), 0)
            .unwrap();
        let force = Policy { replace: Replace::Force, ..policy };
        assert!(write_bytes(&fifo, b"x", &force).unwrap_err().to_string().contains("a FIFO"));
        // A missing folder is said before anything is written.
        let e = check_path(&d.join("no/such/r.json"), &policy).unwrap_err().to_string();
        assert!(e.contains("the folder") && e.contains("does not exist"), "{e}");
        let e = check_path(&report.join("r.json"), &policy).unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
    }

    #[test]
    fn another_output_of_the_run_is_refused_before_it_exists() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("out")).unwrap();
        let image = d.join("out/a.png");
        let outputs = [image.as_path()];
        let policy = Policy { replace: Replace::Force, outputs: &outputs, ..Default::default() };
        for spelling in [d.join("out/a.png"), d.join("out/../out/a.png")] {
            let e = check_path(&spelling, &policy).unwrap_err().to_string();
            assert!(e.contains("this run's output"), "{e}");
        }
        assert!(check_path(&d.join("out/b.png"), &policy).is_ok());
    }

    #[test]
    fn a_job_whose_file_fails_commits_none_and_keeps_what_was_there() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (png, exr) = (d.join("a.png"), d.join("a.aov.exr"));
        std::fs::write(&png, b"previous").unwrap();
        let policy = Policy::default();
        let first = stage_bytes(&png, b"new image", &policy).unwrap();
        let second = stage(&exr, &policy, |_| Err("write failed: No space left on device".into()));
        assert!(second.is_err());
        drop(first);
        assert_eq!(std::fs::read(&png).unwrap(), b"previous", "the earlier file was replaced");
        assert!(!exr.exists());
        let names: Vec<_> = std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(names, ["a.png"], "temporaries left");
        // Both written: both committed.
        let files = vec![stage_bytes(&png, b"new image", &policy).unwrap(), stage_bytes(&exr, b"layers", &policy).unwrap()];
        commit_all(files).unwrap();
        assert_eq!(std::fs::read(&png).unwrap(), b"new image");
        assert_eq!(std::fs::read(&exr).unwrap(), b"layers");
    }

    #[test]
    fn a_rename_that_fails_takes_back_the_new_files_of_the_job() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (fresh, kept, blocked) = (d.join("fresh.png"), d.join("kept.png"), d.join("blocked.exr"));
        std::fs::write(&kept, b"before").unwrap();
        let policy = Policy::default();
        let files = vec![
            stage_bytes(&fresh, b"new", &policy).unwrap(),
            stage_bytes(&kept, b"new", &policy).unwrap(),
            stage_bytes(&blocked, b"new", &policy).unwrap(),
        ];
        // A folder with a file in it, put where the last one goes after it was staged: its rename fails.
        std::fs::create_dir(&blocked).unwrap();
        std::fs::write(blocked.join("x"), b"").unwrap();
        assert!(commit_all(files).is_err());
        assert!(!fresh.exists(), "a file the job put where nothing was stays after its failure");
        assert!(kept.exists(), "a file that was there before the run was removed");
        let left: Vec<_> = std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name()).collect();
        assert!(!left.iter().any(|n| n.to_string_lossy().starts_with(TEMP_PREFIX)), "{left:?}");
    }
}
