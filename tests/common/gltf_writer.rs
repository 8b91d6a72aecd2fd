//! Builds small glTF files for the loader's tests: the JSON with serde_json, the binary data in one
//! buffer, written as `.gltf` with an embedded base64 buffer, `.gltf` + external `.bin`, or `.glb`.
//!
//! The JSON is a public field so a test can break any part of a valid file before writing it.

#![allow(dead_code)] // each test binary uses a different subset

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

pub const U8: u32 = 5121;
pub const U16: u32 = 5123;
pub const U32: u32 = 5125;
pub const FLOAT: u32 = 5126;

/// How the binary buffer is stored.
#[derive(Clone, Copy, Debug)]
pub enum Container {
    Embedded,
    External,
    Glb,
}

pub struct GltfWriter {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Default for GltfWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl GltfWriter {
    /// An empty glTF 2.0 asset with one (default) scene and no nodes.
    pub fn new() -> Self {
        Self { json: json!({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}]}), bin: Vec::new() }
    }

    /// Appends `value` to the top-level array `key` (created if absent) and returns its index.
    pub fn push(&mut self, key: &str, value: Value) -> usize {
        let array = self.json[key].as_array_mut();
        match array {
            Some(a) => {
                a.push(value);
                a.len() - 1
            }
            None => {
                self.json[key] = json!([value]);
                0
            }
        }
    }

    /// Adds `bytes` as a buffer view (4-byte aligned) and returns the view index.
    pub fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut view = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(s) = stride {
            view["byteStride"] = json!(s);
        }
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", view)
    }

    /// A float VEC3 accessor (POSITION or NORMAL), with the `min`/`max` the spec asks for.
    pub fn vec3(&mut self, data: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        let finite = |k: usize| data.iter().map(move |v| v[k]).filter(|x| x.is_finite());
        let min: Vec<f32> = (0..3).map(|k| finite(k).fold(f32::MAX, f32::min)).collect();
        let max: Vec<f32> = (0..3).map(|k| finite(k).fold(f32::MIN, f32::max)).collect();
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5126, "count": data.len(), "type": "VEC3", "min": min, "max": max}),
        )
    }

    /// A SCALAR index accessor of component type U8, U16 or U32.
    pub fn indices(&mut self, data: &[u32], component_type: u32) -> usize {
        let bytes: Vec<u8> = match component_type {
            U8 => data.iter().map(|&i| i as u8).collect(),
            U16 => data.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => data.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes, None);
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": component_type, "count": data.len(), "type": "SCALAR"}),
        )
    }

    /// A primitive JSON object: POSITION, optional NORMAL, optional u32 indices. Add "mode" or
    /// "material" to the returned value as needed.
    pub fn primitive(&mut self, positions: &[[f32; 3]], normals: Option<&[[f32; 3]]>, indices: Option<&[u32]>) -> Value {
        let mut p = json!({"attributes": {"POSITION": self.vec3(positions)}});
        if let Some(n) = normals {
            p["attributes"]["NORMAL"] = json!(self.vec3(n));
        }
        if let Some(i) = indices {
            p["indices"] = json!(self.indices(i, U32));
        }
        p
    }

    pub fn mesh(&mut self, primitives: Vec<Value>) -> usize {
        self.push("meshes", json!({"primitives": primitives}))
    }

    pub fn node(&mut self, node: Value) -> usize {
        self.push("nodes", node)
    }

    /// Adds a node as a root of scene 0.
    pub fn root(&mut self, node: Value) -> usize {
        let i = self.node(node);
        if let Some(roots) = self.json["scenes"][0]["nodes"].as_array_mut() {
            roots.push(json!(i));
        }
        i
    }

    /// Adds a KHR_lights_punctual light and returns its index (reference it from a node with
    /// `"extensions": {"KHR_lights_punctual": {"light": i}}`).
    pub fn light(&mut self, light: Value) -> usize {
        self.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        let lights = &mut self.json["extensions"]["KHR_lights_punctual"]["lights"];
        if !lights.is_array() {
            *lights = json!([]);
        }
        let a = lights.as_array_mut().expect("just made an array");
        a.push(light);
        a.len() - 1
    }

    /// An accessor over `bytes` (`count` elements of `type_` — "VEC2", "VEC4", ... — in
    /// `component_type`), normalised or not: TEXCOORD, COLOR_0, TANGENT in any encoding.
    pub fn accessor(&mut self, bytes: &[u8], component_type: u32, type_: &str, count: usize, normalized: bool) -> usize {
        let view = self.view(bytes, None);
        let mut a = json!({"bufferView": view, "componentType": component_type, "count": count, "type": type_});
        if normalized {
            a["normalized"] = json!(true);
        }
        self.push("accessors", a)
    }

    /// A float accessor of `N`-component elements ("VEC2" for N = 2, "VEC4" for 4, ...).
    pub fn floats<const N: usize>(&mut self, data: &[[f32; N]]) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let type_ = if N == 1 { "SCALAR".to_owned() } else { format!("VEC{N}") };
        self.accessor(&bytes, FLOAT, &type_, data.len(), false)
    }

    /// Embeds `bytes` (an encoded image) in the binary buffer and adds an image naming its buffer
    /// view; returns the image index.
    pub fn image_in_view(&mut self, bytes: &[u8], mime: &str) -> usize {
        let view = self.view(bytes, None);
        self.push("images", json!({"bufferView": view, "mimeType": mime}))
    }

    /// Adds an image as a base64 data URI; returns the image index.
    pub fn image_data_uri(&mut self, bytes: &[u8], mime: &str) -> usize {
        self.push("images", json!({"uri": format!("data:{mime};base64,{}", base64(bytes))}))
    }

    /// Adds a texture of image `source` with an optional sampler object; returns the texture index.
    pub fn texture(&mut self, source: usize, sampler: Option<Value>) -> usize {
        let mut t = json!({"source": source});
        if let Some(s) = sampler {
            t["sampler"] = json!(self.push("samplers", s));
        }
        self.push("textures", t)
    }

    /// Adds a material and returns its index.
    pub fn material(&mut self, material: Value) -> usize {
        self.push("materials", material)
    }

    /// Adds `name` to extensionsUsed (once).
    pub fn uses_extension(&mut self, name: &str) {
        let used = &mut self.json["extensionsUsed"];
        if !used.is_array() {
            *used = json!([]);
        }
        let a = used.as_array_mut().expect("just made an array");
        if !a.iter().any(|e| e == name) {
            a.push(json!(name));
        }
    }

    /// The complete JSON with buffer 0 stored as `container` says.
    pub fn finished_json(&self, container: Container, bin_name: &str) -> Value {
        let mut json = self.json.clone();
        if !self.bin.is_empty() && json.get("buffers").is_none() {
            let mut buffer = json!({"byteLength": self.bin.len()});
            match container {
                Container::Embedded => {
                    buffer["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64(&self.bin)))
                }
                Container::External => buffer["uri"] = json!(bin_name),
                Container::Glb => {}
            }
            json["buffers"] = json!([buffer]);
        }
        json
    }

    /// Writes `<dir>/<stem>.gltf` (or `.glb`), plus `<stem>.bin` for `External`; returns the path.
    pub fn write(&self, dir: &Path, stem: &str, container: Container) -> PathBuf {
        let bin_name = format!("{stem}.bin");
        let json = serde_json::to_vec(&self.finished_json(container, &bin_name)).expect("serialisable");
        let (path, bytes) = match container {
            Container::Embedded => (dir.join(format!("{stem}.gltf")), json),
            Container::External => {
                std::fs::write(dir.join(&bin_name), &self.bin).expect("write .bin");
                (dir.join(format!("{stem}.gltf")), json)
            }
            Container::Glb => (dir.join(format!("{stem}.glb")), glb(&json, &self.bin)),
        };
        std::fs::write(&path, bytes).expect("write glTF");
        path
    }
}

/// An RGBA8 image of `width` × `height` pixels (`rgba`, rows from the top) encoded as PNG.
pub fn png(width: u32, height: u32, rgba: &[u8]) -> Vec<u8> {
    encode(
        image::DynamicImage::ImageRgba8(image::RgbaImage::from_raw(width, height, rgba.to_vec()).expect("w·h·4 bytes")),
        image::ImageFormat::Png,
    )
}

/// `img` encoded as `format` (PNG of any pixel type the crate writes, or JPEG of RGB8).
pub fn encode(img: image::DynamicImage, format: image::ImageFormat) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, format).expect("encode the test image");
    out.into_inner()
}

/// The GLB container: 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros.
pub fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let mut json = json.to_vec();
    json.extend(std::iter::repeat_n(b' ', pad(json.len())));
    let mut bin = bin.to_vec();
    bin.extend(std::iter::repeat_n(0, pad(bin.len())));
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Standard base64 with padding (RFC 4648), enough for data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}
