//! A VkPipelineCache kept on disk between runs, so a driver that stores compiled pipelines in it can
//! skip recompiling them on the next start.
//!
//! The file holds exactly what vkGetPipelineCacheData returned. It is handed back to the driver only
//! when it is a regular file under a size cap whose header names this device and driver build
//! (vendorID, deviceID, pipelineCacheUUID): drivers are meant to reject foreign data themselves, but
//! not every driver does so gracefully. Nothing about the file is ever an error — missing,
//! unreadable, unwritable or corrupt only means an empty cache, logged — because the cache is purely
//! an optimisation.
//!
//! Threads: pipelines may be created through `raw` from several threads at once (the cache is made
//! without EXTERNALLY_SYNCHRONIZED, so the driver synchronises it), and `save` may run meanwhile
//! (vkGetPipelineCacheData has no externally synchronised parameter; a mutex keeps two saves from
//! writing the file at once). Only destruction needs exclusive access, which `Drop` has.

use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::ffi::OsString;
use std::fmt;
use std::fs;
use std::hash::{Hash, Hasher};
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Names the cache directory, or disables the cache with `0` or `off`.
pub const ENV_VAR: &str = "ILLUME_PIPELINE_CACHE";

/// Larger files are neither read nor written: no real pipeline cache comes near this, so such a
/// file is not one of ours.
const MAX_FILE_BYTES: u64 = 512 << 20;

/// VkPipelineCacheHeaderVersionOne: four u32 and a 16-byte UUID, little-endian on every host.
const HEADER_BYTES: usize = 32;

/// Where the cache file lives.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CacheLocation {
    /// `$ILLUME_PIPELINE_CACHE` (`0` or `off` disables the cache), else `$XDG_CACHE_HOME/illume`,
    /// else `$HOME/.cache/illume`, else disabled. The file in that directory is named after the
    /// device and driver build, so two drivers never share one.
    #[default]
    Default,
    /// No file is read or written: the cache lasts as long as this process.
    Disabled,
    /// Exactly this file, whatever the device (the header check keeps another driver's data out).
    File(PathBuf),
}

impl CacheLocation {
    fn file(&self, identity: &Identity) -> Option<PathBuf> {
        match self {
            CacheLocation::Default => default_dir(|key| std::env::var_os(key)).map(|dir| dir.join(identity.file_name())),
            CacheLocation::Disabled => None,
            CacheLocation::File(path) => Some(path.clone()),
        }
    }
}

/// The directory [`CacheLocation::Default`] stands for, given an environment lookup such as
/// `std::env::var_os`; None when the cache is disabled or there is nowhere to put it.
fn default_dir(env: impl Fn(&str) -> Option<OsString>) -> Option<PathBuf> {
    let set = |key: &str| env(key).filter(|value| !value.is_empty());
    if let Some(value) = set(ENV_VAR) {
        let off = value.to_str().is_some_and(|s| s == "0" || s.eq_ignore_ascii_case("off"));
        return (!off).then(|| PathBuf::from(value));
    }
    // The XDG base-directory spec says a relative XDG_CACHE_HOME is invalid and to be ignored.
    if let Some(xdg) = set("XDG_CACHE_HOME").map(PathBuf::from).filter(|p| p.is_absolute()) {
        return Some(xdg.join("illume"));
    }
    set("HOME").map(|home| PathBuf::from(home).join(".cache").join("illume"))
}

/// Who a cache blob belongs to: the identity fields of its header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Identity {
    vendor_id: u32,
    device_id: u32,
    uuid: [u8; vk::UUID_SIZE],
}

impl Identity {
    fn of(device: &Device) -> Self {
        // SAFETY: `physical` was enumerated from this instance, which the device keeps alive.
        let p = unsafe { device.instance.raw.get_physical_device_properties(device.physical) };
        Identity { vendor_id: p.vendor_id, device_id: p.device_id, uuid: p.pipeline_cache_uuid }
    }

    fn file_name(&self) -> String {
        let uuid: String = self.uuid.iter().map(|b| format!("{b:02x}")).collect();
        format!("pipelines-{:04x}-{:04x}-{uuid}.bin", self.vendor_id, self.device_id)
    }
}

/// Why a blob is not handed to the driver.
#[derive(Debug, PartialEq, Eq)]
enum Rejected {
    /// Not a pipeline cache at all: surprising, so it is warned about.
    Malformed(String),
    /// A well-formed cache of another device or driver build: expected after a driver update.
    Foreign(String),
}

fn check_header(data: &[u8], this: &Identity) -> std::result::Result<(), Rejected> {
    if data.len() < HEADER_BYTES {
        return Err(Rejected::Malformed(format!("{} bytes, shorter than the {HEADER_BYTES}-byte header", data.len())));
    }
    let word = |i: usize| u32::from_le_bytes([data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]]);
    let (size, version) = (word(0), word(1));
    if (size as usize) < HEADER_BYTES || size as usize > data.len() {
        return Err(Rejected::Malformed(format!("header size {size} is invalid for {} bytes", data.len())));
    }
    let one = vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32;
    if version != one {
        return Err(Rejected::Malformed(format!("header version {version}, expected {one}")));
    }
    let mut uuid = [0; vk::UUID_SIZE];
    uuid.copy_from_slice(&data[16..HEADER_BYTES]);
    let found = Identity { vendor_id: word(2), device_id: word(3), uuid };
    if (found.vendor_id, found.device_id) != (this.vendor_id, this.device_id) {
        return Err(Rejected::Foreign(format!(
            "written for vendor {:#x} device {:#x}, this is vendor {:#x} device {:#x}",
            found.vendor_id, found.device_id, this.vendor_id, this.device_id
        )));
    }
    if found.uuid != this.uuid {
        return Err(Rejected::Foreign("written by another driver build (pipelineCacheUUID differs)".into()));
    }
    Ok(())
}

/// Why the cache file at `path` is not to be read or written, if it is not: a symbolic link (it
/// could name any file; as root, a system file that a save would replace), anything but a regular
/// file (a FIFO would block the read, a rename would replace a device node), or a file in a folder
/// that is not the user's own ([`refused_folder`]). None where there is no file yet, in a folder of
/// the user's.
fn refused(path: &Path) -> Option<String> {
    let meta = match fs::symlink_metadata(path) {
        Ok(meta) => Some(meta),
        Err(e) if e.kind() == ErrorKind::NotFound => None,
        Err(e) => return Some(e.to_string()),
    };
    if let Some(meta) = &meta {
        if meta.file_type().is_symlink() {
            return Some("a symbolic link".into());
        }
        if !meta.is_file() {
            return Some("not a regular file".into());
        }
    }
    refused_folder(path)
}

/// The folder the cache file at `path` lives in.
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Why the folder of the cache file at `path` is not one to keep a cache in, if it is not: it must
/// be a folder itself (not a symbolic link to one), owned by the effective user, and writable by
/// nobody else — another user who may write there could swap the file for a link between the check
/// and the use, or plant a cache the driver would be handed. None also where it does not exist yet
/// (a save creates it, then checks it).
fn refused_folder(path: &Path) -> Option<String> {
    use std::os::unix::fs::PermissionsExt;
    let dir = folder(path);
    let shown = dir.display();
    match fs::symlink_metadata(dir) {
        Err(e) if e.kind() == ErrorKind::NotFound => None,
        Err(e) => Some(format!("cannot inspect the folder {shown}: {e}")),
        Ok(d) if d.file_type().is_symlink() => Some(format!("the folder {shown} is a symbolic link")),
        Ok(d) if !d.is_dir() => Some(format!("{shown} is not a folder")),
        Ok(d) if !owned_by_us(&d) => Some(format!("the folder {shown} belongs to another user")),
        Ok(d) if d.permissions().mode() & 0o022 != 0 => {
            Some(format!("the folder {shown} is writable by other users (mode {:o})", d.permissions().mode() & 0o7777))
        }
        Ok(_) => None,
    }
}

/// Whether the effective user owns what `meta` describes.
fn owned_by_us(meta: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    meta.uid() == rustix::process::geteuid().as_raw()
}

/// The file's bytes when it is a regular file under the cap with a header for this device; None,
/// logged, otherwise.
fn read_seed(path: &Path, this: &Identity) -> Option<Vec<u8>> {
    let shown = path.display();
    // The kind is checked before opening, so that a FIFO or device file cannot block the open, and
    // the open refuses a link swapped in since (O_NOFOLLOW) and does not wait for a FIFO's writer.
    let meta = match fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == ErrorKind::NotFound => {
            log::debug!("pipeline cache {shown}: no file yet, starting empty");
            return None;
        }
        Err(e) => {
            log::debug!("pipeline cache {shown}: {e}; starting empty");
            return None;
        }
    };
    if let Some(why) = refused(path) {
        log::warn!("pipeline cache {shown}: {why}; ignored");
        return None;
    }
    if meta.len() > MAX_FILE_BYTES {
        log::warn!("pipeline cache {shown}: {} is over the {} cap; ignored", size(meta.len()), size(MAX_FILE_BYTES));
        return None;
    }
    let mut data = Vec::new();
    let open = || {
        use std::os::unix::fs::OpenOptionsExt;
        let flags = rustix::fs::OFlags::NOFOLLOW | rustix::fs::OFlags::NONBLOCK;
        fs::OpenOptions::new().read(true).custom_flags(flags.bits() as i32).open(path)
    };
    // One byte past the cap, in case the file grew after the check.
    if let Err(e) = open().and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_end(&mut data)) {
        log::debug!("pipeline cache {shown}: cannot read: {e}; starting empty");
        return None;
    }
    if data.len() as u64 > MAX_FILE_BYTES {
        log::warn!("pipeline cache {shown}: grew past the {} cap while read; ignored", size(MAX_FILE_BYTES));
        return None;
    }
    match check_header(&data, this) {
        Ok(()) => Some(data),
        Err(Rejected::Malformed(why)) => {
            log::warn!("pipeline cache {shown}: corrupt ({why}); starting empty");
            None
        }
        Err(Rejected::Foreign(why)) => {
            log::debug!("pipeline cache {shown}: {why}; starting empty");
            None
        }
    }
}

/// Writes through the output policy ([`crate::output::stage`]: a temporary file in the same folder
/// and a rename, so the file is always either the old contents or the new; never through a symbolic
/// link, never over anything but a regular file), only in a folder of the user's (see [`refused`]).
fn write_atomically(path: &Path, data: &[u8]) -> std::result::Result<(), String> {
    let dir = folder(path);
    fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    if let Some(why) = refused(path) {
        return Err(format!("{why}; left alone"));
    }
    // Synced before the rename, so a crash cannot leave a short file under the real name. A rename
    // replaces a link swapped in since the check, not the file it names.
    let fill =
        |mut file: &fs::File| file.write_all(data).and_then(|()| file.sync_all()).map_err(|e| format!("write failed: {e}"));
    let message = |e: crate::Error| match e {
        crate::Error::Output { message, .. } => message,
        e => e.to_string(),
    };
    crate::output::stage(path, &crate::output::Policy::default(), fill).and_then(|f| f.commit()).map_err(message)
}

/// Length and hash of a blob: enough to tell whether the file already holds it.
type Fingerprint = (usize, u64);

fn fingerprint(data: &[u8]) -> Fingerprint {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    data.hash(&mut hasher);
    (data.len(), hasher.finish())
}

fn size(bytes: u64) -> String {
    match bytes {
        0..1024 => format!("{bytes} B"),
        1024..0x10_0000 => format!("{} KiB", bytes / 1024),
        _ => format!("{:.1} MiB", bytes as f64 / f64::from(1 << 20)),
    }
}

/// A VkPipelineCache seeded from, and saved to, a file. Pass `raw` to vkCreate*Pipelines.
///
/// Send and Sync: pipeline creation through `raw` and `save` may run on any threads at once (see the
/// module notes). The owner must make sure no pipeline creation using `raw` is still running when
/// this is dropped; pipelines made through the cache do not need it afterwards.
pub struct PipelineCache {
    device: Arc<Device>,
    pub raw: vk::PipelineCache,
    path: Option<PathBuf>,
    loaded: usize,
    /// What the file holds now (the loaded or last saved data), so `save` skips an unchanged
    /// rewrite; None while the file holds nothing of ours. The lock also serialises saves.
    on_disk: Mutex<Option<Fingerprint>>,
}

fn create(device: &Device, seed: Option<&[u8]>) -> Result<vk::PipelineCache> {
    let info = match seed {
        Some(data) => vk::PipelineCacheCreateInfo::default().initial_data(data),
        None => vk::PipelineCacheCreateInfo::default(),
    };
    // SAFETY: the seed passed the header check for this device and outlives the call; no flags, so
    // the driver synchronises concurrent pipeline creation. The cache is destroyed in Drop.
    device.create("vkCreatePipelineCache", || unsafe { device.raw.create_pipeline_cache(&info, None) })
}

impl PipelineCache {
    /// Creates the cache, seeded from `location`'s file when that holds a cache for this device and
    /// driver build, else empty. Fails only when vkCreatePipelineCache does.
    pub fn open(device: &Arc<Device>, location: &CacheLocation) -> Result<Self> {
        let identity = Identity::of(device);
        // A folder that is not the user's own is not used at all (the render goes on without it).
        let path = location.file(&identity).filter(|p| match refused_folder(p) {
            Some(why) => {
                log::warn!("pipeline cache not used: {why}");
                false
            }
            None => true,
        });
        let seed = path.as_deref().and_then(|p| read_seed(p, &identity));
        let (raw, seeded) = match create(device, seed.as_deref()) {
            Ok(raw) => (raw, seed),
            // The header fits yet the driver refused the data: one more try without it.
            Err(e) if seed.is_some() => {
                log::warn!("pipeline cache: the driver refused the saved data ({e}); starting empty");
                (create(device, None)?, None)
            }
            Err(e) => return Err(e),
        };
        device.name(raw, "illume pipeline cache");
        let cache = PipelineCache {
            device: device.clone(),
            raw,
            path,
            loaded: seeded.as_ref().map_or(0, Vec::len),
            on_disk: Mutex::new(seeded.as_deref().map(fingerprint)),
        };
        log::debug!("{cache}");
        Ok(cache)
    }

    /// Writes the cache's current contents to its file, unless the file already holds them. Drop
    /// calls this; the owner may call it earlier too, e.g. once every pipeline is made, so a later
    /// crash does not lose them. Problems are logged, never returned: the cache is an optimisation.
    pub fn save(&self) {
        let Some(path) = &self.path else { return };
        // SAFETY: `raw` is live until Drop, which cannot run during this `&self` call; the call needs
        // no external synchronisation, so pipeline creation on other threads may go on.
        let data = match unsafe { self.device.raw.get_pipeline_cache_data(self.raw) } {
            Ok(data) => data,
            Err(e) => {
                log::warn!("pipeline cache: vkGetPipelineCacheData failed ({e:?}); not saved");
                return;
            }
        };
        if data.len() as u64 > MAX_FILE_BYTES {
            log::warn!("pipeline cache: {} is over the {} cap; not saved", size(data.len() as u64), size(MAX_FILE_BYTES));
            return;
        }
        let print = fingerprint(&data);
        let mut on_disk = self.on_disk.lock().unwrap_or_else(|e| e.into_inner());
        if *on_disk == Some(print) {
            log::debug!("pipeline cache {}: unchanged, not rewritten", path.display());
            return;
        }
        match write_atomically(path, &data) {
            Ok(()) => {
                *on_disk = Some(print);
                log::debug!("pipeline cache: saved {} to {}", size(data.len() as u64), path.display());
            }
            Err(why) => log::debug!("pipeline cache {}: not saved: {why}", path.display()),
        }
    }

    /// The file the cache is read from and saved to; None when disabled.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// How many bytes of saved data seeded the cache (0: it started empty).
    pub fn loaded_bytes(&self) -> usize {
        self.loaded
    }
}

/// A report line: "pipeline cache: 12 KiB loaded from PATH", "... empty, saving to PATH", "... disabled".
impl fmt::Display for PipelineCache {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.path, self.loaded) {
            (None, _) => write!(f, "pipeline cache: disabled"),
            (Some(path), 0) => write!(f, "pipeline cache: empty, saving to {}", path.display()),
            (Some(path), n) => write!(f, "pipeline cache: {} loaded from {}", size(n as u64), path.display()),
        }
    }
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        self.save();
        // SAFETY: the owner guarantees no pipeline creation using `raw` is in flight, and `&mut self`
        // rules out a concurrent `save`. The device outlives the cache: `self.device` drops after this.
        unsafe { self.device.raw.destroy_pipeline_cache(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    const THIS: Identity = Identity { vendor_id: 0x10005, device_id: 0, uuid: [7; vk::UUID_SIZE] };

    fn header(size: u32, version: u32, id: &Identity) -> Vec<u8> {
        let mut h: Vec<u8> = [size, version, id.vendor_id, id.device_id].iter().flat_map(|w| w.to_le_bytes()).collect();
        h.extend_from_slice(&id.uuid);
        h
    }

    fn malformed(data: &[u8]) -> bool {
        matches!(check_header(data, &THIS), Err(Rejected::Malformed(_)))
    }

    fn foreign(data: &[u8]) -> bool {
        matches!(check_header(data, &THIS), Err(Rejected::Foreign(_)))
    }

    #[test]
    fn a_header_for_this_device_is_accepted_with_or_without_a_payload() {
        assert_eq!(check_header(&header(32, 1, &THIS), &THIS), Ok(()));
        let mut data = header(32, 1, &THIS);
        data.extend_from_slice(&[0xab; 100]);
        assert_eq!(check_header(&data, &THIS), Ok(()));
        // A longer header (a later header version may add fields) is fine as long as it fits.
        let mut data = header(40, 1, &THIS);
        data.extend_from_slice(&[0; 8]);
        assert_eq!(check_header(&data, &THIS), Ok(()));
    }

    #[test]
    fn another_driver_build_or_device_is_foreign() {
        let other_build = Identity { uuid: [8; vk::UUID_SIZE], ..THIS };
        assert!(foreign(&header(32, 1, &other_build)));
        assert!(foreign(&header(32, 1, &Identity { vendor_id: 0x10de, ..THIS })));
        assert!(foreign(&header(32, 1, &Identity { device_id: 1, ..THIS })));
    }

    #[test]
    fn short_garbage_and_wrong_versions_are_malformed() {
        assert!(malformed(&[]));
        assert!(malformed(&header(32, 1, &THIS)[..31]));
        assert!(malformed(b"not a pipeline cache, just some text....."));
        assert!(malformed(&[0xff; 64]));
        assert!(malformed(&header(16, 1, &THIS)), "header size under 32");
        assert!(malformed(&header(64, 1, &THIS)), "header size past the data");
        assert!(malformed(&header(32, 0, &THIS)), "version 0");
        assert!(malformed(&header(32, 2, &THIS)), "version 2");
        // Big-endian fields are not a valid header either.
        let mut swapped: Vec<u8> = [32u32, 1, THIS.vendor_id, THIS.device_id].iter().flat_map(|w| w.to_be_bytes()).collect();
        swapped.extend_from_slice(&THIS.uuid);
        assert!(malformed(&swapped));
    }

    fn env<'a>(vars: &'a [(&str, &str)]) -> impl Fn(&str) -> Option<OsString> + 'a {
        let map: HashMap<&str, &str> = vars.iter().copied().collect();
        move |key| map.get(key).map(OsString::from)
    }

    #[test]
    fn the_default_directory_follows_the_variable_then_xdg_then_home() {
        let all = [(ENV_VAR, "/srv/cache"), ("XDG_CACHE_HOME", "/xdg"), ("HOME", "/home/u")];
        assert_eq!(default_dir(env(&all)), Some(PathBuf::from("/srv/cache")));
        assert_eq!(default_dir(env(&all[1..])), Some(PathBuf::from("/xdg/illume")));
        assert_eq!(default_dir(env(&all[2..])), Some(PathBuf::from("/home/u/.cache/illume")));
        assert_eq!(default_dir(env(&[])), None);
        // A relative directory given on purpose is used as it is.
        assert_eq!(default_dir(env(&[(ENV_VAR, "cache")])), Some(PathBuf::from("cache")));
    }

    #[test]
    fn zero_or_off_disables_even_with_a_home() {
        for off in ["0", "off", "OFF", "Off"] {
            assert_eq!(default_dir(env(&[(ENV_VAR, off), ("HOME", "/home/u")])), None, "{off}");
        }
    }

    #[test]
    fn empty_and_relative_values_fall_through() {
        let vars = [(ENV_VAR, ""), ("XDG_CACHE_HOME", "relative/xdg"), ("HOME", "/home/u")];
        assert_eq!(default_dir(env(&vars)), Some(PathBuf::from("/home/u/.cache/illume")));
        assert_eq!(default_dir(env(&[("XDG_CACHE_HOME", ""), ("HOME", "")])), None);
    }

    #[test]
    fn file_names_are_keyed_by_the_driver() {
        let name = THIS.file_name();
        assert_eq!(name, format!("pipelines-10005-0000-{}.bin", "07".repeat(16)));
        assert_ne!(name, Identity { uuid: [8; vk::UUID_SIZE], ..THIS }.file_name());
        assert_eq!(CacheLocation::File("/x/y.bin".into()).file(&THIS), Some(PathBuf::from("/x/y.bin")));
        assert_eq!(CacheLocation::Disabled.file(&THIS), None);
    }

    #[test]
    fn sizes_read_naturally() {
        assert_eq!(size(32), "32 B");
        assert_eq!(size(123 * 1024 + 5), "123 KiB");
        assert_eq!(size(3 << 20), "3.0 MiB");
    }

    #[test]
    fn only_a_folder_of_the_users_own_that_no_one_else_may_write_holds_a_cache() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let mine = tmp.path().join("mine");
        fs::create_dir(&mine).unwrap();
        fs::set_permissions(&mine, fs::Permissions::from_mode(0o755)).unwrap();
        assert_eq!(refused_folder(&mine.join("p.bin")), None);
        assert_eq!(refused_folder(&tmp.path().join("not-yet/p.bin")), None, "a save creates it, then checks it");
        for mode in [0o777, 0o775, 0o757, 0o1777] {
            fs::set_permissions(&mine, fs::Permissions::from_mode(mode)).unwrap();
            let why = refused_folder(&mine.join("p.bin")).unwrap_or_else(|| panic!("mode {mode:o} accepted"));
            assert!(why.contains("writable by other users"), "{why}");
        }
        fs::set_permissions(&mine, fs::Permissions::from_mode(0o700)).unwrap();
        let link = tmp.path().join("link");
        std::os::unix::fs::symlink(&mine, &link).unwrap();
        assert!(refused_folder(&link.join("p.bin")).is_some_and(|w| w.contains("symbolic link")));
        // Another user's folder: as root, one given to nobody; otherwise root's /.
        let theirs = if rustix::process::geteuid().is_root() {
            let dir = tmp.path().join("nobodys");
            fs::create_dir(&dir).unwrap();
            fs::set_permissions(&dir, fs::Permissions::from_mode(0o700)).unwrap();
            std::os::unix::fs::chown(&dir, Some(65534), Some(65534)).unwrap();
            dir
        } else {
            PathBuf::from("/")
        };
        assert!(refused_folder(&theirs.join("p.bin")).is_some_and(|w| w.contains("another user")));
    }

    #[test]
    fn the_cache_can_be_shared_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<PipelineCache>();
    }
}
