//! The binary glTF container (GLB): a 12-byte header, a JSON chunk, an optional BIN chunk, and
//! chunks of other types, which are skipped. Read here rather than by `gltf::Glb`, which refuses
//! bytes after the declared length (glTF-Validator: a warning, GLB_EXTRA_DATA) and computes
//! `length - 12` unchecked.
//!
//! What is refused is what glTF-Validator reports as an error: a bad magic or version, a declared
//! length below 20 or past the end of the file, a chunk header or data cut short, a chunk length that
//! is not a multiple of 4, a first chunk that is not JSON, an empty JSON chunk, a second JSON or BIN
//! chunk, and a BIN chunk that is not the second chunk.

/// The chunks of a GLB file that illume uses.
#[derive(Debug)]
pub(crate) struct Glb<'a> {
    pub json: &'a [u8],
    pub bin: Option<&'a [u8]>,
    /// How many bytes follow the declared length (ignored).
    pub trailing: usize,
}

const JSON: u32 = 0x4E4F_534A;
const BIN: u32 = 0x004E_4942;

fn word(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB file into its chunks; the error is one line starting "malformed GLB".
pub(crate) fn split(bytes: &[u8]) -> Result<Glb<'_>, String> {
    let bad = |why: &str| format!("malformed GLB: {why}");
    let (Some(magic), Some(version), Some(length)) = (word(bytes, 0), word(bytes, 4), word(bytes, 8)) else {
        return Err(bad("header is truncated or declares a length below 20 bytes"));
    };
    if magic != u32::from_le_bytes(*b"glTF") {
        return Err(bad("the magic is not 'glTF'"));
    }
    if version != 2 {
        return Err(bad(&format!("container version {version} is not supported (only 2 is)")));
    }
    let length = length as usize;
    if length < 20 {
        return Err(bad("header is truncated or declares a length below 20 bytes"));
    }
    if length > bytes.len() {
        return Err(bad(&format!("the header declares {length} bytes, more than the file holds")));
    }
    let body = &bytes[..length];
    let (mut at, mut json, mut bin) = (12, None, None);
    let mut chunk = 0;
    while at < body.len() {
        let (Some(size), Some(kind)) = (word(body, at), word(body, at + 4)) else {
            return Err(bad(&format!("chunk {chunk}'s header is cut short")));
        };
        let size = size as usize;
        if !size.is_multiple_of(4) {
            return Err(bad(&format!("chunk {chunk}'s length {size} is not a multiple of 4")));
        }
        let data = body
            .get(at + 8..)
            .and_then(|rest| rest.get(..size))
            .ok_or_else(|| bad(&format!("chunk {chunk}'s data is cut short")))?;
        match (chunk, kind) {
            (0, JSON) if size == 0 => return Err(bad("the JSON chunk is empty")),
            (0, JSON) => json = Some(data),
            (0, _) => return Err(bad("the first chunk is not the JSON chunk")),
            (_, JSON) => return Err(bad("a second JSON chunk")),
            (1, BIN) => bin = Some(data),
            (_, BIN) if bin.is_some() => return Err(bad("a second BIN chunk")),
            (_, BIN) => return Err(bad("the BIN chunk must be the second chunk")),
            // Chunks of other types are for extensions; glTF-Validator warns and reads on.
            _ => {}
        }
        at += 8 + size;
        chunk += 1;
    }
    let json = json.ok_or_else(|| bad("no JSON chunk"))?;
    Ok(Glb { json, bin, trailing: bytes.len() - length })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
        [&(data.len() as u32).to_le_bytes()[..], kind, data].concat()
    }

    fn glb(chunks: &[Vec<u8>], extra: &[u8]) -> Vec<u8> {
        let body: Vec<u8> = chunks.concat();
        let length = 12 + body.len();
        [b"glTF".as_slice(), &2u32.to_le_bytes(), &(length as u32).to_le_bytes(), &body, extra].concat()
    }

    #[test]
    fn chunks_and_trailing_bytes() {
        let bytes = glb(&[chunk(b"JSON", b"{}  "), chunk(b"BIN\0", &[1, 2, 3, 4]), chunk(b"XYZW", &[0; 4])], b"tail");
        let g = split(&bytes).unwrap();
        assert_eq!((g.json, g.bin, g.trailing), (&b"{}  "[..], Some(&[1u8, 2, 3, 4][..]), 4));
        let bytes = glb(&[chunk(b"JSON", b"{}  ")], b"");
        let g = split(&bytes).unwrap();
        assert_eq!((g.bin, g.trailing), (None, 0));
    }

    #[test]
    fn what_the_validator_calls_an_error_is_refused() {
        let json = chunk(b"JSON", b"{}  ");
        let bin = chunk(b"BIN\0", &[0; 4]);
        let unknown = chunk(b"XYZW", &[0; 4]);
        for (bytes, why) in [
            (b"glTF\x02\x00\x00\x00".to_vec(), "truncated"),
            (glb(&[chunk(b"BIN\0", &[0; 4])], b""), "first chunk"),
            (glb(&[chunk(b"JSON", b"")], b""), "empty"),
            (glb(&[json.clone(), json.clone()], b""), "second JSON"),
            (glb(&[json.clone(), bin.clone(), bin.clone()], b""), "second BIN"),
            (glb(&[json.clone(), unknown, bin.clone()], b""), "must be the second"),
            (glb(&[[&5u32.to_le_bytes()[..], b"JSON{}   "].concat()], b""), "not a multiple of 4"),
            (glb(&[json.clone(), 4u32.to_le_bytes().to_vec()], b""), "header is cut short"),
            (glb(&[json.clone(), [&8u32.to_le_bytes()[..], b"BIN\0", &[0; 4]].concat()], b""), "data is cut short"),
        ] {
            let err = split(&bytes).err().unwrap_or_default();
            assert!(err.starts_with("malformed GLB") && err.contains(why), "{why}: {err}");
        }
        let mut long = glb(&[json], b"");
        long[8] += 4;
        assert!(split(&long).unwrap_err().contains("more than the file holds"));
        let mut v1 = glb(&[chunk(b"JSON", b"{}  ")], b"");
        v1[4] = 1;
        assert!(split(&v1).unwrap_err().contains("version 1"));
    }
}
