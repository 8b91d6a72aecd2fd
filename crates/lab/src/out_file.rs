//! The one way the lab writes a report file: through the engine's write policy
//! ([`illume::output::write_bytes`]): checked against what the run reads and may replace, written
//! into a temporary file beside it, then renamed over it, so a failed write leaves neither a partial
//! file nor a damaged earlier one.

use illume::output::Policy;
use illume::{Error, Result};
use std::path::Path;

/// The error for a report file that cannot be written.
pub(crate) fn output_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.to_path_buf(), message: e.to_string() }
}

/// Writes `bytes` to `path` under `policy`.
pub fn write(path: &Path, bytes: &[u8], policy: &Policy<'_>) -> Result<()> {
    illume::output::write_bytes(path, bytes, policy)
}

/// Writes `value` as pretty-printed JSON, with a final line break.
pub fn write_json(path: &Path, value: &impl serde::Serialize, policy: &Policy<'_>) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| output_error(path, e))?;
    text.push('\n');
    write(path, text.as_bytes(), policy)
}

#[cfg(test)]
mod tests {
    use illume::output::Policy;

    #[test]
    fn writes_whole_files_and_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.json");
        super::write_json(&path, &serde_json::json!({ "a": 1 }), &Policy::default()).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "{\n  \"a\": 1\n}\n");
        assert!(super::write(&dir.path().join("no/such/dir/r.json"), b"x", &Policy::default()).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
    }
}
