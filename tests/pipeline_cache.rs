//! The on-disk pipeline cache on lavapipe with validation on: a fresh location gets a valid file that
//! the next open loads, and a corrupt, unwritable, odd or disabled location is never an error.

use illume::vulkan::{CacheLocation, Device, DeviceSelector, Instance, PipelineCache};
use std::fs;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// A validation-enabled device on lavapipe (ILLUME_TEST_DEVICE overrides the choice). A missing
/// device fails the test, loudly.
fn device() -> Arc<Device> {
    let selector =
        std::env::var("ILLUME_TEST_DEVICE").map(|s| DeviceSelector::parse(&s)).unwrap_or(DeviceSelector::Name("llvmpipe".into()));
    match Instance::new(true).and_then(|instance| Device::new(Arc::new(instance), &selector)) {
        Ok(device) => device,
        Err(e) => panic!(
            "this test needs Vulkan with lavapipe and the validation layer, and found none: {e}\n\
             install: apt-get install mesa-vulkan-drivers libvulkan1 vulkan-validationlayers"
        ),
    }
}

/// Fails the test if the validation layer reported anything since the last check.
fn assert_clean(device: &Device, what: &str) {
    let messages = device.instance.validation.take();
    assert!(messages.is_empty(), "validation messages during {what}:\n{}", messages.join("\n"));
}

/// Checks that `path` holds a pipeline cache for `device`: a VkPipelineCacheHeaderVersionOne with
/// this device's vendorID, deviceID and pipelineCacheUUID. Returns the file's length.
fn assert_valid_file(device: &Device, path: &Path) -> usize {
    let data = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(data.len() >= 32, "{} bytes, shorter than a header", data.len());
    let word = |i: usize| u32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
    // SAFETY: `physical` belongs to the live instance the device holds.
    let p = unsafe { device.instance.raw.get_physical_device_properties(device.physical) };
    assert!(word(0) >= 32 && word(0) as usize <= data.len(), "header size {}", word(0));
    assert_eq!(word(1), 1, "header version");
    assert_eq!((word(2), word(3)), (p.vendor_id, p.device_id), "vendor and device");
    assert_eq!(data[16..32], p.pipeline_cache_uuid, "pipelineCacheUUID");
    data.len()
}

#[cfg(unix)]
fn inode(path: &Path) -> u64 {
    std::os::unix::fs::MetadataExt::ino(&fs::metadata(path).unwrap())
}

#[test]
fn a_fresh_location_gets_a_valid_file_that_the_next_open_loads() {
    let device = device();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("not/yet/there/pipelines.bin");
    let location = CacheLocation::File(path.clone());

    let cache = PipelineCache::open(&device, &location).unwrap();
    assert_eq!(cache.loaded_bytes(), 0);
    assert_eq!(cache.path(), Some(path.as_path()));
    assert!(!path.exists(), "open must not write");
    cache.save();
    let saved = assert_valid_file(&device, &path);
    drop(cache);
    assert_eq!(assert_valid_file(&device, &path), saved, "drop saved the same data");

    let cache = PipelineCache::open(&device, &location).unwrap();
    println!("{cache}");
    assert!(cache.loaded_bytes() > 0, "the second open loads the file");
    assert_eq!(cache.loaded_bytes(), saved);
    assert!(cache.to_string().contains("loaded from"), "{cache}");
    // Unchanged data is not rewritten: a rewrite would be a rename, hence a new inode.
    #[cfg(unix)]
    let before = inode(&path);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| cache.save());
        }
    });
    drop(cache);
    #[cfg(unix)]
    assert_eq!(inode(&path), before, "unchanged cache data was rewritten");
    assert_valid_file(&device, &path);
    let names: Vec<_> = fs::read_dir(path.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["pipelines.bin"], "no temporary files are left behind");
    assert_clean(&device, "open, save, reopen");
}

#[test]
fn drop_saves_without_an_explicit_save() {
    let device = device();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("pipelines.bin");
    drop(PipelineCache::open(&device, &CacheLocation::File(path.clone())).unwrap());
    assert_valid_file(&device, &path);
    assert_clean(&device, "open and drop");
}

#[test]
fn a_corrupt_or_foreign_file_opens_empty_and_is_replaced() {
    let device = device();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("pipelines.bin");
    let location = CacheLocation::File(path.clone());
    let valid = {
        drop(PipelineCache::open(&device, &location).unwrap());
        fs::read(&path).unwrap()
    };
    let mut other_driver = valid.clone();
    other_driver[16] ^= 0xff;
    let mut wrong_version = valid.clone();
    wrong_version[4] = 2;
    let garbage: Vec<u8> = (0..4096u32).map(|i| (i * 31 % 251) as u8).collect();
    for (what, bytes) in [
        ("garbage", garbage),
        ("empty", vec![]),
        ("truncated header", valid[..20].to_vec()),
        ("another driver build", other_driver),
        ("header version 2", wrong_version),
    ] {
        fs::write(&path, &bytes).unwrap();
        let cache = PipelineCache::open(&device, &location).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(cache.loaded_bytes(), 0, "{what} was loaded");
        drop(cache);
        assert_valid_file(&device, &path);
        assert_clean(&device, what);
    }
}

#[test]
fn an_unwritable_location_is_not_an_error() {
    let device = device();
    let tmp = tempfile::tempdir().unwrap();

    // Under a regular file no directory can be made, whoever runs the test (root included).
    let file = tmp.path().join("a-file");
    fs::write(&file, "not a directory").unwrap();
    let cache = PipelineCache::open(&device, &CacheLocation::File(file.join("cache/pipelines.bin"))).unwrap();
    assert_eq!(cache.loaded_bytes(), 0);
    cache.save();
    drop(cache);
    assert_eq!(fs::read_to_string(&file).unwrap(), "not a directory");

    // A read-only directory; as root writes still succeed, so only then may the file appear.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = tmp.path().join("read-only");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        let writable = fs::write(ro.join("probe"), "").is_ok();
        let path = ro.join("sub/pipelines.bin");
        let cache = PipelineCache::open(&device, &CacheLocation::File(path.clone())).unwrap();
        cache.save();
        drop(cache);
        if !writable {
            assert!(!ro.join("sub").exists(), "wrote into a read-only directory");
        }
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    }
    assert_clean(&device, "unwritable locations");
}

#[test]
fn a_fifo_or_directory_at_the_path_is_left_alone_without_blocking() {
    let device = device();
    let tmp = tempfile::tempdir().unwrap();

    let dir = tmp.path().join("a-directory");
    fs::create_dir(&dir).unwrap();
    let cache = PipelineCache::open(&device, &CacheLocation::File(dir.clone())).unwrap();
    assert_eq!(cache.loaded_bytes(), 0);
    drop(cache);
    assert!(dir.is_dir());

    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let fifo = tmp.path().join("a-fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo failed");
        // Opening a FIFO for reading blocks until a writer comes: open on a thread, with a deadline.
        let (send, receive) = std::sync::mpsc::channel();
        let (d, location) = (device.clone(), CacheLocation::File(fifo.clone()));
        std::thread::spawn(move || {
            let cache = PipelineCache::open(&d, &location);
            let _ = send.send(cache.map(|c| c.loaded_bytes()).map_err(|e| e.to_string()));
        });
        let loaded = receive.recv_timeout(Duration::from_secs(30)).expect("open blocked on a FIFO");
        assert_eq!(loaded, Ok(0));
        assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo(), "save replaced the FIFO");
    }
    assert_clean(&device, "a FIFO and a directory");
}

#[test]
fn disabled_reads_and_writes_nothing() {
    let device = device();
    let cache = PipelineCache::open(&device, &CacheLocation::Disabled).unwrap();
    assert_eq!(cache.path(), None);
    assert_eq!(cache.loaded_bytes(), 0);
    assert_eq!(cache.to_string(), "pipeline cache: disabled");
    cache.save();
    drop(cache);
    assert_clean(&device, "a disabled cache");
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_or_another_users_folder_is_never_read_or_written_through() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let device = device();
    let tmp = tempfile::tempdir().unwrap();
    // A link at the cache's path to a file of someone else's making: the save leaves both alone.
    let target = tmp.path().join("precious.conf");
    fs::write(&target, b"keep me").unwrap();
    fs::set_permissions(&target, fs::Permissions::from_mode(0o644)).unwrap();
    let link = tmp.path().join("pipelines.bin");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let cache = PipelineCache::open(&device, &CacheLocation::File(link.clone())).unwrap();
    cache.save();
    drop(cache);
    assert_eq!(fs::read(&target).unwrap(), b"keep me", "the save wrote through the link");
    assert_eq!(fs::metadata(&target).unwrap().mode() & 0o777, 0o644, "the link's target changed mode");
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
    // A link to a valid cache file is not read either.
    let real = tmp.path().join("real.bin");
    drop(PipelineCache::open(&device, &CacheLocation::File(real.clone())).unwrap());
    assert_valid_file(&device, &real);
    let to_real = tmp.path().join("to-real.bin");
    std::os::unix::fs::symlink(&real, &to_real).unwrap();
    assert_eq!(PipelineCache::open(&device, &CacheLocation::File(to_real)).unwrap().loaded_bytes(), 0);
    // A folder another user owns: as root, one given to nobody; otherwise root's /tmp itself.
    let theirs = if rustix::process::geteuid().is_root() {
        let dir = tmp.path().join("nobodys");
        fs::create_dir(&dir).unwrap();
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o777)).unwrap();
        std::os::unix::fs::chown(&dir, Some(65534), Some(65534)).unwrap();
        dir
    } else {
        std::env::temp_dir()
    };
    assert_ne!(fs::metadata(&theirs).unwrap().uid(), rustix::process::geteuid().as_raw());
    let path = theirs.join(format!("illume-test-{}-pipelines.bin", std::process::id()));
    drop(PipelineCache::open(&device, &CacheLocation::File(path.clone())).unwrap());
    assert!(!path.exists(), "a cache was written into another user's folder");
    assert_clean(&device, "links and another user's folder");
}

#[cfg(unix)]
#[test]
fn a_folder_others_may_write_is_not_used() {
    use std::os::unix::fs::PermissionsExt;
    let device = device();
    let tmp = tempfile::tempdir().unwrap();
    let open = tmp.path().join("world-writable");
    fs::create_dir(&open).unwrap();
    fs::set_permissions(&open, fs::Permissions::from_mode(0o777)).unwrap();
    let path = open.join("pipelines.bin");
    let cache = PipelineCache::open(&device, &CacheLocation::File(path.clone())).unwrap();
    assert_eq!(cache.path(), None, "a cache in a folder anyone may write is used");
    drop(cache);
    assert!(!path.exists(), "a cache was written into a folder anyone may write");
    assert_clean(&device, "a world-writable folder");
}
