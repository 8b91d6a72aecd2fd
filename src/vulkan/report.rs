//! What `illume info` reports beside each device's limits — what `vulkaninfo --summary` shows that
//! a profiler needs: the loader's version, the instance layers installed (is the validation layer
//! there), the driver manifests and which of them this process loaded, and per device its memory
//! heaps and types, its queue families with their timestamp bits, and the driver library that
//! serves its calls.

use super::device::Device;
use super::instance::Instance;
use crate::error::Result;
use ash::vk;
use std::path::{Path, PathBuf};

/// One instance layer.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LayerInfo {
    pub name: String,
    /// The Vulkan version the layer was written against.
    pub spec_version: String,
    pub implementation_version: u32,
    pub description: String,
}

/// One driver (ICD) manifest file.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DriverManifest {
    pub path: PathBuf,
    /// `ICD.library_path`: the driver library the loader opens.
    pub library_path: Option<String>,
    /// `ICD.api_version`.
    pub api_version: Option<String>,
    /// Its library as this process has it mapped (the loader opens every manifest's library; see
    /// [`DriverInUse`] for the one a device's calls go to); None where it is not mapped or
    /// /proc/self/maps cannot be read.
    pub mapped_library: Option<PathBuf>,
}

/// The driver that serves a device: the mapped library holding the device's vkQueueSubmit, as
/// vkGetDeviceProcAddr returned it (the driver's own entry point, or the first layer's when a
/// layer such as validation intercepts it), and the manifest that names that library.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DriverInUse {
    pub library: PathBuf,
    pub manifest: Option<PathBuf>,
}

/// The driver manifests, and how the list was made.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DriverManifests {
    /// Where the loader looks: "VK_DRIVER_FILES" or "VK_ICD_FILENAMES" when set (they replace the
    /// search), else "search path" (with VK_ADD_DRIVER_FILES first when set).
    pub source: String,
    /// The files and directories looked in, in the loader's order.
    pub searched: Vec<PathBuf>,
    pub manifests: Vec<DriverManifest>,
}

/// The loader and what it can load.
#[derive(Clone, Debug, serde::Serialize)]
pub struct InstanceReport {
    /// vkEnumerateInstanceVersion: the loader's Vulkan version.
    pub loader_version: String,
    pub layers: Vec<LayerInfo>,
    pub validation_layer: bool,
    pub drivers: DriverManifests,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct MemoryHeap {
    pub index: u32,
    pub size_bytes: u64,
    pub flags: Vec<String>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct MemoryType {
    pub index: u32,
    pub heap: u32,
    pub flags: Vec<String>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct QueueFamily {
    pub index: u32,
    pub flags: Vec<String>,
    pub queue_count: u32,
    /// Bits of a timestamp that count (0: no timestamps on this family).
    pub timestamp_valid_bits: u32,
    pub min_image_transfer_granularity: [u32; 3],
}

/// One physical device's memory and queues.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceReport {
    /// None where no logical device could be made on it, or /proc/self/maps cannot be read.
    pub driver_in_use: Option<DriverInUse>,
    pub memory_heaps: Vec<MemoryHeap>,
    pub memory_types: Vec<MemoryType>,
    pub queue_families: Vec<QueueFamily>,
}

fn version(v: u32) -> String {
    format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
}

/// A flags value's names ("DEVICE_LOCAL | HOST_VISIBLE" as ash prints it, split; none for 0).
fn flag_names(debug: String) -> Vec<String> {
    debug.split(" | ").map(str::trim).filter(|s| !s.is_empty() && *s != "empty" && *s != "(empty)").map(String::from).collect()
}

impl InstanceReport {
    /// The loader's facts; made after `instance`, so that the driver it loaded is mapped.
    pub fn new(instance: &Instance) -> Result<Self> {
        let entry = &instance.entry;
        // SAFETY: plain queries on a loaded entry.
        let (api, layers) = unsafe { (entry.try_enumerate_instance_version(), entry.enumerate_instance_layer_properties()) };
        let api = api.map_err(|r| crate::error::Error::vk("vkEnumerateInstanceVersion", r))?;
        let layers = layers.map_err(|r| crate::error::Error::vk("vkEnumerateInstanceLayerProperties", r))?;
        let layers: Vec<LayerInfo> = layers
            .iter()
            .map(|l| LayerInfo {
                name: l.layer_name_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default(),
                spec_version: version(l.spec_version),
                implementation_version: l.implementation_version,
                description: l.description_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default(),
            })
            .collect();
        Ok(InstanceReport {
            loader_version: version(api.unwrap_or(vk::API_VERSION_1_0)),
            validation_layer: layers.iter().any(|l| l.name == "VK_LAYER_KHRONOS_validation"),
            layers,
            drivers: DriverManifests::find(&|k| std::env::var_os(k), mappings().as_deref()),
        })
    }
}

/// A file mapped into this process: its address range and path.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub start: usize,
    pub end: usize,
    pub path: PathBuf,
}

/// The files mapped into this process (Linux: /proc/self/maps), None where that is unreadable.
fn mappings() -> Option<Vec<Mapping>> {
    let maps = std::fs::read_to_string("/proc/self/maps").ok()?;
    // Each line: start-end perms offset dev inode [path].
    Some(
        maps.lines()
            .filter_map(|l| {
                let mut f = l.split_whitespace();
                let (start, end) = f.next()?.split_once('-')?;
                let path = f.nth(4).filter(|p| p.starts_with('/'))?;
                Some(Mapping {
                    start: usize::from_str_radix(start, 16).ok()?,
                    end: usize::from_str_radix(end, 16).ok()?,
                    path: PathBuf::from(path),
                })
            })
            .collect(),
    )
}

/// The colon-separated paths of an environment variable.
fn paths(value: &std::ffi::OsStr) -> Vec<PathBuf> {
    std::env::split_paths(value).filter(|p| !p.as_os_str().is_empty()).collect()
}

impl DriverManifests {
    /// The manifests the loader considers on Linux (the Vulkan-Loader's "Driver Discovery on
    /// Linux": VK_DRIVER_FILES or VK_ICD_FILENAMES replace the search; VK_ADD_DRIVER_FILES comes
    /// before it; then icd.d under XDG_CONFIG_HOME, XDG_CONFIG_DIRS, /etc, XDG_DATA_HOME and
    /// XDG_DATA_DIRS), each with its library's path among `mapped`.
    pub fn find(env: &dyn Fn(&str) -> Option<std::ffi::OsString>, mapped: Option<&[Mapping]>) -> Self {
        let set = |k: &str| env(k).filter(|v| !v.is_empty());
        let (source, searched) =
            if let Some((k, v)) = ["VK_DRIVER_FILES", "VK_ICD_FILENAMES"].iter().find_map(|k| set(k).map(|v| (k, v))) {
                (k.to_string(), paths(&v))
            } else {
                let home = env("HOME").map(PathBuf::from);
                let or_home =
                    |k: &str, rel: &str| set(k).map(|v| paths(&v)).unwrap_or_else(|| home.iter().map(|h| h.join(rel)).collect());
                let or_default = |k: &str, d: &str| set(k).map(|v| paths(&v)).unwrap_or_else(|| paths(d.as_ref()));
                let mut dirs: Vec<PathBuf> = set("VK_ADD_DRIVER_FILES").map(|v| paths(&v)).unwrap_or_default();
                let icd = |v: Vec<PathBuf>| v.into_iter().map(|d| d.join("vulkan/icd.d")).collect::<Vec<_>>();
                dirs.extend(icd(or_home("XDG_CONFIG_HOME", ".config")));
                dirs.extend(icd(or_default("XDG_CONFIG_DIRS", "/etc/xdg")));
                dirs.extend(icd(vec!["/etc".into()]));
                dirs.extend(icd(or_home("XDG_DATA_HOME", ".local/share")));
                dirs.extend(icd(or_default("XDG_DATA_DIRS", "/usr/local/share:/usr/share")));
                ("search path".to_string(), dirs)
            };
        let mut manifests = Vec::new();
        for place in &searched {
            let mut files: Vec<PathBuf> = if place.is_dir() {
                std::fs::read_dir(place)
                    .map(|d| {
                        d.filter_map(|e| e.ok().map(|e| e.path()))
                            .filter(|p| p.extension().is_some_and(|x| x == "json"))
                            .collect()
                    })
                    .unwrap_or_default()
            } else if place.is_file() {
                vec![place.clone()]
            } else {
                Vec::new()
            };
            files.sort();
            manifests.extend(files.into_iter().map(|f| DriverManifest::read(&f, mapped)));
        }
        DriverManifests { source, searched, manifests }
    }
}

impl DriverManifest {
    fn read(path: &Path, mapped: Option<&[Mapping]>) -> Self {
        let json: Option<serde_json::Value> = std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok());
        let field = |k: &str| json.as_ref().and_then(|j| j["ICD"][k].as_str()).map(String::from);
        let library_path = field("library_path");
        let mapped_library = library_path.as_deref().and_then(|lib| {
            // An absolute path, one relative to the manifest, or a bare name dlopen searches for.
            let lib = Path::new(lib);
            let bare = lib.components().count() == 1;
            let real =
                std::fs::canonicalize(if lib.is_absolute() || bare { lib.to_path_buf() } else { path.with_file_name(lib) }).ok();
            let found =
                mapped?.iter().find(|m| Some(&m.path) == real.as_ref() || (bare && m.path.file_name() == lib.file_name()));
            found.map(|m| m.path.clone())
        });
        DriverManifest { path: path.to_path_buf(), library_path, api_version: field("api_version"), mapped_library }
    }
}

impl DriverInUse {
    /// The library serving `device`'s calls, and its manifest among `manifests`.
    pub fn of(device: &Device, manifests: &DriverManifests) -> Option<Self> {
        let submit = device.raw.fp_v1_0().queue_submit as usize;
        let library = mappings()?.into_iter().find(|m| (m.start..m.end).contains(&submit))?.path;
        let manifest = manifests.manifests.iter().find(|m| m.mapped_library.as_ref() == Some(&library)).map(|m| m.path.clone());
        Some(DriverInUse { library, manifest })
    }
}

impl DeviceReport {
    /// The memory and queue families of `pd`, and `driver_in_use` (found with a logical device on
    /// it, [`DriverInUse::of`]).
    pub fn new(instance: &Instance, pd: vk::PhysicalDevice, driver_in_use: Option<DriverInUse>) -> Self {
        // SAFETY: `pd` was enumerated from this live instance; both are plain queries.
        let (memory, families) = unsafe {
            (instance.raw.get_physical_device_memory_properties(pd), instance.raw.get_physical_device_queue_family_properties(pd))
        };
        DeviceReport {
            driver_in_use,
            memory_heaps: (0..memory.memory_heap_count)
                .map(|i| {
                    let h = memory.memory_heaps[i as usize];
                    MemoryHeap { index: i, size_bytes: h.size, flags: flag_names(format!("{:?}", h.flags)) }
                })
                .collect(),
            memory_types: (0..memory.memory_type_count)
                .map(|i| {
                    let t = memory.memory_types[i as usize];
                    MemoryType { index: i, heap: t.heap_index, flags: flag_names(format!("{:?}", t.property_flags)) }
                })
                .collect(),
            queue_families: families
                .iter()
                .enumerate()
                .map(|(i, f)| QueueFamily {
                    index: i as u32,
                    flags: flag_names(format!("{:?}", f.queue_flags)),
                    queue_count: f.queue_count,
                    timestamp_valid_bits: f.timestamp_valid_bits,
                    min_image_transfer_granularity: [
                        f.min_image_transfer_granularity.width,
                        f.min_image_transfer_granularity.height,
                        f.min_image_transfer_granularity.depth,
                    ],
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::OsString;

    #[test]
    fn flag_names_split_ash_debug_output() {
        assert_eq!(
            flag_names(format!("{:?}", vk::MemoryPropertyFlags::DEVICE_LOCAL | vk::MemoryPropertyFlags::HOST_VISIBLE)),
            ["DEVICE_LOCAL", "HOST_VISIBLE"]
        );
        assert!(flag_names(format!("{:?}", vk::MemoryHeapFlags::empty())).is_empty());
    }

    #[test]
    fn driver_files_replace_the_search_and_the_mapped_library_is_found() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("libvulkan_fake.so");
        std::fs::write(&lib, b"").unwrap();
        let manifest = dir.path().join("fake_icd.json");
        std::fs::write(
            &manifest,
            r#"{"file_format_version": "1.0.0", "ICD": {"library_path": "./libvulkan_fake.so", "api_version": "1.3.0"}}"#,
        )
        .unwrap();
        let value = OsString::from(manifest.as_os_str());
        let env = |k: &str| (k == "VK_DRIVER_FILES").then(|| value.clone());
        let real = std::fs::canonicalize(&lib).unwrap();
        let mapping = Mapping { start: 0x1000, end: 0x2000, path: real.clone() };
        let found = DriverManifests::find(&env, Some(&[mapping]));
        assert_eq!(found.source, "VK_DRIVER_FILES");
        assert_eq!(found.manifests.len(), 1);
        let m = &found.manifests[0];
        assert_eq!((m.api_version.as_deref(), m.mapped_library.as_ref()), (Some("1.3.0"), Some(&real)));
        assert_eq!(DriverManifests::find(&env, Some(&[])).manifests[0].mapped_library, None);
    }

    #[test]
    fn the_search_path_follows_the_xdg_variables() {
        let env = |k: &str| match k {
            "HOME" => Some(OsString::from("/home/u")),
            "XDG_DATA_DIRS" => Some(OsString::from("/opt/share:/usr/share")),
            _ => None,
        };
        let found = DriverManifests::find(&env, None);
        assert_eq!(found.source, "search path");
        let searched: Vec<&str> = found.searched.iter().map(|p| p.to_str().unwrap()).collect();
        assert_eq!(
            searched,
            [
                "/home/u/.config/vulkan/icd.d",
                "/etc/xdg/vulkan/icd.d",
                "/etc/vulkan/icd.d",
                "/home/u/.local/share/vulkan/icd.d",
                "/opt/share/vulkan/icd.d",
                "/usr/share/vulkan/icd.d"
            ]
        );
    }
}
