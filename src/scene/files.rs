//! Reading the files a scene names, as untrusted input: the path policy, regular files only, a
//! size cap checked before reading, each file read once, and only the buffers a mesh uses.
//!
//! The policy (docs/robustness.md): a buffer URI is a relative path resolved inside the scene's
//! folder. Absolute paths, `file:` URIs, `..` that leaves the folder (also percent-encoded) and
//! symbolic links whose target lies outside it are refused unless [`PathPolicy::Anywhere`]. Devices,
//! FIFOs, sockets and directories are refused from their metadata, before any open; the open itself
//! is non-blocking, and the opened descriptor is checked again, so a file swapped for a FIFO in
//! between cannot block the read. Error messages name the file and the rule, never bytes read.

use super::conventions::label;
use super::printable;
use gltf::buffer::Source;
use std::cell::OnceCell;
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Component, Path, PathBuf};

/// Where the external files a scene names may be.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PathPolicy {
    /// Only inside the scene file's folder (its subfolders included). The default.
    #[default]
    SceneFolder,
    /// Anywhere the process may read: absolute paths, `file:` URIs, `..`, links out of the folder.
    Anywhere,
}

/// What a texture whose image illume cannot use does to the load: an image only in an extension
/// (KHR_texture_basisu, EXT_texture_webp, ...), no image, or an image file that cannot be read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ImagePolicy {
    /// A warning naming the texture ([`super::Scene::warnings`]); the material's factors are used.
    #[default]
    Fallback,
    /// An error naming the texture (`--strict`).
    Strict,
}

/// How a scene and the files it names are read.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    pub paths: PathPolicy,
    /// The largest scene file, and the largest buffer (its declared `byteLength`), in bytes.
    pub max_file_size: u64,
    /// When the scene is drawn (default: its rest pose).
    pub time: super::SceneTime,
    /// What a texture whose image illume cannot use does.
    pub images: ImagePolicy,
    /// The texture budget: the most pixels the scene's textures may decode to, summed over the
    /// images its drawn materials read (once per colour space and sampler an image is read with),
    /// checked against the images' headers before any pixel is decoded.
    pub max_texture_pixels: u64,
    /// The triangle budget: the most triangles, and the most vertices, the drawn scene's mesh
    /// instances may expand to, counted from the node tree before any mesh is copied.
    pub max_triangles: u64,
}

impl LoadOptions {
    /// 2 GiB: above any buffer a GPU scene of [`super::validate::MAX_VERTICES`]-sized meshes needs
    /// in practice, far below what would exhaust a batch machine's memory.
    pub const DEFAULT_MAX_FILE_SIZE: u64 = 2 << 30;
    /// 2^28 pixels: 1 GiB of RGBA8 texels, one 16384² texture (the largest side Vulkan devices
    /// commonly allow, and the per-image limit) or 256 textures of 1024².
    pub const DEFAULT_MAX_TEXTURE_PIXELS: u64 = 1 << 28;
    /// 2^25 (33.5 M) triangles and as many vertices: 0.8 GiB of flattened 28-byte vertices and
    /// 12-byte triangles for a mesh with normals (half a vertex per triangle), 2.8 GiB at most (as
    /// many vertices with surface inputs, 76 bytes each); a render on lavapipe holds about 2.6 times
    /// that at its peak (measured: 13 M triangles, 0.9 GB). Far above the scenes illume renders (a
    /// 4.5 M-vertex sphere is its largest test).
    pub const DEFAULT_MAX_TRIANGLES: u64 = 1 << 25;
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            paths: PathPolicy::default(),
            max_file_size: Self::DEFAULT_MAX_FILE_SIZE,
            time: Default::default(),
            images: ImagePolicy::default(),
            max_texture_pixels: Self::DEFAULT_MAX_TEXTURE_PIXELS,
            max_triangles: Self::DEFAULT_MAX_TRIANGLES,
        }
    }
}

/// What kind of file `t` is, for "is not a regular file (a FIFO)".
fn kind(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a plain file"
    }
}

/// Opens `path` for reading if it is a regular file: metadata first (no open of a device or
/// FIFO at all), then a non-blocking open, then the descriptor's own metadata. Returns the file and
/// its length.
fn open_regular(path: &Path) -> Result<(File, u64), String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(format!("is not a regular file ({})", kind(meta.file_type())));
    }
    // O_NONBLOCK: should the path have become a FIFO since the check, the open does not wait for a
    // writer; on a regular file it changes nothing. O_NOCTTY: a terminal never becomes ours.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags((rustix::fs::OFlags::NONBLOCK | rustix::fs::OFlags::NOCTTY).bits() as i32)
        .open(path)
        .map_err(|e| e.to_string())?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(format!("is not a regular file ({})", kind(meta.file_type())));
    }
    Ok((file, meta.len()))
}

/// Reads a whole regular file of at most `limit` bytes (the scene file itself).
pub(crate) fn read_capped(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    let (file, len) = open_regular(path)?;
    if len > limit {
        return Err(format!("is larger than the {limit}-byte limit (--max-file-size)"));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // take(limit + 1): a file that grows while it is read is still bounded, and detected.
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(format!("is larger than the {limit}-byte limit (--max-file-size)"));
    }
    Ok(bytes)
}

/// Reads the first `length` bytes of a regular file; an error if it is shorter.
fn read_prefix(path: &Path, length: u64) -> Result<Vec<u8>, String> {
    let (file, len) = open_regular(path)?;
    if len < length {
        return Err("is shorter than the byteLength it is declared with".into());
    }
    let mut bytes = Vec::with_capacity(length as usize);
    file.take(length).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if (bytes.len() as u64) < length {
        return Err("is shorter than the byteLength it is declared with".into());
    }
    Ok(bytes)
}

/// RFC 3986 percent-decoding; None if an escape is malformed or the result is not UTF-8.
pub(crate) fn percent_decode(uri: &str) -> Option<String> {
    String::from_utf8(percent_decode_bytes(uri)?).ok()
}

/// RFC 3986 percent-decoding to bytes; None if an escape is malformed.
fn percent_decode_bytes(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).filter(|h| h.iter().all(u8::is_ascii_hexdigit))?;
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// The bytes of a `data:` URI (RFC 2397): `data:[<media type>][;base64],<data>`, the data base64
/// when the parameters end with `;base64`, else percent-encoded octets.
pub(crate) fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let rest = uri.strip_prefix("data:").ok_or("not a data URI")?;
    let (header, data) = rest.split_once(',').ok_or("a data URI needs a ',' before its data")?;
    if header.rsplit(';').next().is_some_and(|p| p.eq_ignore_ascii_case("base64")) {
        base64::decode(data).map_err(|e| format!("bad base64: {e}"))
    } else {
        percent_decode_bytes(data).ok_or_else(|| "malformed percent-encoding".into())
    }
}

/// Whether `uri` names a scheme other than `file:` (`http:`, ...): one illume never reads.
fn has_scheme(uri: &str) -> bool {
    percent_decode(uri).is_some_and(|d| d.contains(':') && !d.starts_with("file:"))
}

/// The file a (non-`data:`) URI names, under `policy`. `folder` is the scene's folder; `what` names
/// the file's role in the message when it cannot be read ("external buffer", "image file").
fn resolve(uri: &str, folder: &Path, policy: PathPolicy, what: &str) -> Result<PathBuf, String> {
    let shown = printable(uri);
    let decoded = percent_decode(uri).ok_or_else(|| format!("URI '{shown}' is not valid percent-encoded UTF-8"))?;
    let outside = |why: &str| format!("URI '{shown}' {why}, outside the scene's folder (allowed by --allow-outside-paths)");
    let file = match decoded.strip_prefix("file://").or(decoded.strip_prefix("file:")) {
        Some(_) if policy == PathPolicy::SceneFolder => return Err(outside("is a file: URI")),
        Some(absolute) => PathBuf::from(absolute),
        None if decoded.contains(':') => return Err(format!("URI '{shown}' has an unsupported scheme")),
        None => {
            let relative = Path::new(&decoded);
            if policy == PathPolicy::SceneFolder {
                if relative.has_root() {
                    return Err(outside("is an absolute path"));
                }
                // Lexically first, so the message does not depend on what exists out there.
                let mut depth = 0i64;
                for c in relative.components() {
                    depth += match c {
                        Component::Normal(_) => 1,
                        Component::ParentDir => -1,
                        _ => 0,
                    };
                    if depth < 0 {
                        return Err(outside("leaves the folder with '..'"));
                    }
                }
            }
            folder.join(relative)
        }
    };
    let canonical = file.canonicalize().map_err(|e| format!("cannot read {what} '{shown}': {e}"))?;
    if policy == PathPolicy::SceneFolder {
        let base = folder.canonicalize().map_err(|e| format!("cannot resolve the scene's folder: {e}"))?;
        if !canonical.starts_with(&base) {
            return Err(outside("leads through a symbolic link"));
        }
    }
    Ok(canonical)
}

/// Where one glTF buffer's bytes come from.
enum Origin {
    /// The GLB binary chunk.
    Blob,
    /// No `uri`, and not the GLB binary chunk (a `.gltf`, or a buffer after the first in a `.glb`):
    /// glTF-Validator reads no data for it and reports nothing, so a primitive using it is skipped
    /// with a warning rather than the file refused.
    Unresolved,
    /// A `data:` URI (RFC 2397: base64 or percent-encoded), decoded when first used.
    Data { uri: String, bytes: OnceCell<Vec<u8>> },
    /// An external file: an index into [`Buffers::files`].
    File(usize),
    /// A URI illume cannot read (`http:`, another scheme): the error, given when the buffer is used
    /// (glTF-Validator does not fetch such buffers either, and a file that never uses one is valid).
    Unreadable(String),
}

struct Buffer {
    owner: String,
    length: usize,
    origin: Origin,
}

/// One external file, read at most once for every buffer that names it: its first
/// `length` bytes, the largest `byteLength` among those buffers.
struct ExternalFile {
    path: PathBuf,
    shown: String,
    length: usize,
    bytes: OnceCell<Vec<u8>>,
}

/// A scene's buffers, each read only when an accessor first needs it, each at exactly its declared
/// `byteLength` (so a buffer view past `byteLength` is an error whatever the file's real size).
pub(crate) struct Buffers {
    buffers: Vec<Buffer>,
    files: Vec<ExternalFile>,
    blob: Option<Vec<u8>>,
    /// How many external files have been read (each at most once).
    pub(crate) reads: std::cell::Cell<usize>,
    /// The size cap (`LoadOptions::max_file_size`), also for data made in memory (an accessor
    /// without a buffer view is `count` zeros).
    pub(crate) limit: u64,
    /// The scene's folder and the path policy, for the image files textures name.
    folder: PathBuf,
    paths: PathPolicy,
}

impl Buffers {
    /// Resolves every buffer's source under `options` (paths and sizes are checked here, before
    /// anything is read); nothing is read yet.
    /// `glb`: the file is a `.glb` (its first buffer without `uri` is the binary chunk, `blob`).
    pub(crate) fn new(
        document: &gltf::Document,
        folder: &Path,
        blob: Option<Vec<u8>>,
        glb: bool,
        options: &super::LoadOptions,
    ) -> Result<Self, String> {
        let mut buffers = Vec::new();
        let mut files: Vec<ExternalFile> = Vec::new();
        let mut by_path: HashMap<PathBuf, usize> = HashMap::new();
        for buffer in document.buffers() {
            let owner = label("buffer", buffer.index(), buffer.name());
            let length = buffer.length();
            if length as u64 > options.max_file_size {
                return Err(format!(
                    "{owner} declares byteLength {length}, above the {}-byte limit (--max-file-size)",
                    options.max_file_size
                ));
            }
            let origin = match buffer.source() {
                Source::Bin if glb && buffer.index() == 0 => Origin::Blob,
                Source::Bin => Origin::Unresolved,
                Source::Uri(uri) if uri.starts_with("data:") => Origin::Data { uri: uri.to_owned(), bytes: OnceCell::new() },
                Source::Uri(uri) if has_scheme(uri) => Origin::Unreadable(format!(
                    "{owner}: {}",
                    resolve(uri, folder, options.paths, "external buffer").err().unwrap_or_default()
                )),
                Source::Uri(uri) => {
                    let path = resolve(uri, folder, options.paths, "external buffer").map_err(|e| format!("{owner}: {e}"))?;
                    let f = *by_path.entry(path.clone()).or_insert_with(|| {
                        files.push(ExternalFile { path, shown: printable(uri).into_owned(), length: 0, bytes: OnceCell::new() });
                        files.len() - 1
                    });
                    files[f].length = files[f].length.max(length);
                    Origin::File(f)
                }
            };
            buffers.push(Buffer { owner, length, origin });
        }
        Ok(Buffers {
            buffers,
            files,
            blob,
            reads: 0.into(),
            limit: options.max_file_size,
            folder: folder.to_owned(),
            paths: options.paths,
        })
    }

    /// The file a (non-`data:`) image URI names, under the same path policy as buffers; an error if
    /// it is refused or does not exist.
    pub(crate) fn image_file(&self, uri: &str) -> Result<PathBuf, String> {
        resolve(uri, &self.folder, self.paths, "image file")
    }

    /// Whether buffer `index` has data to read (it is not [`Origin::Unresolved`]; whether its data
    /// can be read is only known when it is).
    pub(crate) fn resolved(&self, index: usize) -> bool {
        self.buffers.get(index).is_none_or(|b| !matches!(b.origin, Origin::Unresolved))
    }

    /// Buffer `index`'s bytes (exactly its `byteLength`), read on first use.
    pub(crate) fn get(&self, index: usize) -> Result<&[u8], String> {
        let b = self.buffers.get(index).ok_or_else(|| format!("buffer {index} does not exist"))?;
        let data: &[u8] = match &b.origin {
            Origin::Blob => {
                self.blob.as_deref().ok_or_else(|| format!("{} refers to the GLB binary chunk, which is missing", b.owner))?
            }
            Origin::Unresolved => return Err(format!("{} has no uri and is not the GLB binary chunk", b.owner)),
            Origin::Unreadable(error) => return Err(error.clone()),
            Origin::Data { uri, bytes } => match bytes.get() {
                Some(bytes) => bytes,
                None => {
                    let decoded = decode_data_uri(uri).map_err(|e| format!("{}: bad data URI: {e}", b.owner))?;
                    bytes.get_or_init(|| decoded)
                }
            },
            Origin::File(f) => {
                let file = &self.files[*f];
                match file.bytes.get() {
                    Some(bytes) => bytes,
                    None => {
                        let read = read_prefix(&file.path, file.length as u64)
                            .map_err(|e| format!("{}: external buffer '{}' {e}", b.owner, file.shown))?;
                        self.reads.set(self.reads.get() + 1);
                        file.bytes.get_or_init(|| read)
                    }
                }
            }
        };
        data.get(..b.length).ok_or_else(|| format!("{} holds fewer bytes than its byteLength {}", b.owner, b.length))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("plain.bin").as_deref(), Some("plain.bin"));
        assert_eq!(percent_decode("bad%2"), None);
        assert_eq!(percent_decode("bad%zz"), None);
        assert_eq!(percent_decode("%FF"), None, "not UTF-8");
    }

    #[test]
    fn data_uris_base64_or_percent_encoded() {
        assert_eq!(decode_data_uri("data:application/gltf-buffer,0").unwrap(), b"0");
        assert_eq!(decode_data_uri("data:,A%20b%00%ff").unwrap(), b"A b\x00\xff");
        assert_eq!(decode_data_uri("data:application/octet-stream;base64,AAEC").unwrap(), [0, 1, 2]);
        assert_eq!(decode_data_uri("data:;BASE64,AAEC").unwrap(), [0, 1, 2]);
        assert_eq!(decode_data_uri("data:text/plain;charset=US-ASCII,hi").unwrap(), b"hi");
        assert!(decode_data_uri("data:application/octet-stream").unwrap_err().contains("','"));
        assert!(decode_data_uri("data:,bad%2").unwrap_err().contains("percent"));
        assert!(decode_data_uri("data:,bad%g0").unwrap_err().contains("percent"));
        assert!(decode_data_uri("data:;base64,@@@@").unwrap_err().contains("base64"));
    }

    #[test]
    fn resolve_keeps_paths_in_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("scene");
        std::fs::create_dir_all(folder.join("sub")).unwrap();
        std::fs::write(folder.join("sub/a.bin"), b"x").unwrap();
        std::fs::write(dir.path().join("outside.bin"), b"x").unwrap();
        let inside = PathPolicy::SceneFolder;
        assert!(resolve("sub/a.bin", &folder, inside, "file").is_ok());
        assert!(resolve("sub/../sub/./a.bin", &folder, inside, "file").is_ok());
        for (uri, why) in [
            ("../outside.bin", "'..'"),
            ("..%2Foutside.bin", "'..'"),
            ("sub/../../outside.bin", "'..'"),
            ("/etc/passwd", "absolute"),
            ("%2Fetc%2Fpasswd", "absolute"),
            ("file:///etc/passwd", "file: URI"),
        ] {
            let err = resolve(uri, &folder, inside, "file").unwrap_err();
            assert!(err.contains(why) && err.contains("--allow-outside-paths"), "{uri}: {err}");
        }
        std::os::unix::fs::symlink(dir.path().join("outside.bin"), folder.join("link.bin")).unwrap();
        let err = resolve("link.bin", &folder, inside, "file").unwrap_err();
        assert!(err.contains("symbolic link"), "{err}");
        for uri in ["../outside.bin", "link.bin", "file:///etc/hostname"] {
            assert!(resolve(uri, &folder, PathPolicy::Anywhere, "file").is_ok(), "{uri}");
        }
    }

    #[test]
    fn only_regular_files_are_opened() {
        let err = read_capped(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(err.contains("not a regular file (a character device)"), "{err}");
        let err = read_capped(Path::new("/"), 1 << 20).unwrap_err();
        assert!(err.contains("a directory"), "{err}");
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        use rustix::fs::{mknodat, FileType, Mode, CWD};
        mknodat(CWD, &fifo, FileType::Fifo, Mode::from_raw_mode(0o600), 0).unwrap();
        // Would block forever if opened for reading without O_NONBLOCK and with no writer.
        let err = read_capped(&fifo, 1 << 20).unwrap_err();
        assert!(err.contains("a FIFO"), "{err}");
        let file = dir.path().join("big");
        std::fs::write(&file, vec![0u8; 100]).unwrap();
        assert!(read_capped(&file, 99).unwrap_err().contains("99-byte limit"));
        assert_eq!(read_capped(&file, 100).unwrap().len(), 100);
        assert_eq!(read_prefix(&file, 10).unwrap().len(), 10);
        assert!(read_prefix(&file, 101).unwrap_err().contains("shorter"));
    }
}
