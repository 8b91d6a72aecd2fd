//! The glTF loader from bytes: every input must load or fail with an error, never panic. External
//! buffers resolve in fuzz/files/ (what the seeds in fuzz/seeds/ name), under the default path policy.
#![no_main]

use illume::scene::{load_from_slice, LoadOptions};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let folder = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/files"));
    if let Err(e) = load_from_slice(data, folder, &LoadOptions::default()) {
        assert!(!e.to_string().contains('\n'), "an error of more than one line: {e}");
    }
});
