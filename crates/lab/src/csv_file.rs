//! The one way the lab writes CSV: the `csv` crate, one serde-serialised row per record, the header
//! from the row type's field names. Fields are quoted only where they must be (a comma, a quote or a
//! line break); `Option::None` is an empty field.

use crate::out_file::output_error;
use illume::output::Policy;
use illume::Result;
use serde::Serialize;
use std::path::Path;

/// Writes `rows` to `path` (whole, through [`crate::out_file::write`]).
pub fn write<T: Serialize>(path: &Path, rows: impl IntoIterator<Item = T>, policy: &Policy<'_>) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| output_error(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| output_error(path, e.error()))?;
    crate::out_file::write(path, &bytes, policy)
}

/// Writes a table whose columns are known only at run time: `header`, then `rows` (as long as it).
pub fn write_records(path: &Path, header: &[String], rows: &[Vec<String>], policy: &Policy<'_>) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in std::iter::once(header).chain(rows.iter().map(Vec::as_slice)) {
        w.write_record(r).map_err(|e| output_error(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| output_error(path, e.error()))?;
    crate::out_file::write(path, &bytes, policy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row<'a> {
        name: &'a str,
        value: f64,
        note: Option<f64>,
        ok: bool,
    }

    #[test]
    fn header_quoting_and_empty_options() {
        let rows = [
            Row { name: "plain", value: 1.5, note: None, ok: true },
            Row { name: "a, \"quoted\" one", value: -2.0, note: Some(0.25), ok: false },
        ];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rows.csv");
        write(&path, &rows, &Policy::default()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "name,value,note,ok\nplain,1.5,,true\n\"a, \"\"quoted\"\" one\",-2.0,0.25,false\n"
        );
        assert!(write(&dir.path().join("no/such/dir.csv"), &rows, &Policy::default()).is_err());
    }
}
