//! Files glTF-Validator reports without errors that a strict reader refuses: each lenient rule of
//! the loader on a small file written here, the generated equivalent of the validator's test asset
//! named in the comment (KhronosGroup/glTF-Validator, test/). CPU only, no Vulkan.

#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::{base64, glb, Container, GltfWriter};
use illume::scene::{self, ImagePolicy, LoadOptions, Scene};
use serde_json::{json, Value};
use std::path::Path;

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// A one-triangle file; `tweak` then changes it.
fn triangle(tweak: impl FnOnce(&mut GltfWriter)) -> GltfWriter {
    let mut w = GltfWriter::new();
    let prim = w.primitive(&TRI, None, Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh}));
    tweak(&mut w);
    w
}

fn load_with(w: &GltfWriter, container: Container, options: &LoadOptions) -> Result<Scene, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", container);
    scene::load_with(&path, options).map_err(|e| e.to_string())
}

fn load(w: &GltfWriter, container: Container) -> Scene {
    load_with(w, container, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn load_bytes(bytes: &[u8], name: &str) -> Result<Scene, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).expect("write");
    scene::load(&path).map_err(|e| e.to_string())
}

fn positions(s: &Scene) -> Vec<[f32; 3]> {
    s.vertices.iter().map(|v| v.position).collect()
}

fn f32_bytes(values: &[[f32; 3]]) -> Vec<u8> {
    values.iter().flatten().flat_map(|x| x.to_le_bytes()).collect()
}

fn assert_one_line(text: &str) {
    assert!(!text.contains('\n'), "not one line: {text:?}");
}

/// base/data/accessor_data/get_elements_sparse.gltf, glTF 2.0 §3.6.2.3: an accessor without a
/// buffer view is zeros; sparse values then replace the elements their indices name.
#[test]
fn accessors_without_a_buffer_view_are_zeros_and_sparse_values_apply() {
    // POSITION: 3 zeros, no buffer view at all.
    let w = triangle(|w| {
        let a = &mut w.json["accessors"][0];
        a.as_object_mut().unwrap().remove("bufferView");
        a["min"] = json!([0, 0, 0]);
        a["max"] = json!([0, 0, 0]);
    });
    let s = load(&w, Container::Embedded);
    assert_eq!(positions(&s), vec![[0.0; 3]; 3]);

    // POSITION: zeros with the sparse values [1,0,0] at 1 and [0,1,0] at 2 → the triangle.
    let w = triangle(|w| {
        let indices = w.view(&[1u8, 2, 0, 0], None);
        let values = w.view(&f32_bytes(&[TRI[1], TRI[2]]), None);
        let a = &mut w.json["accessors"][0];
        a.as_object_mut().unwrap().remove("bufferView");
        a["sparse"] =
            json!({"count": 2, "indices": {"bufferView": indices, "componentType": 5121}, "values": {"bufferView": values}});
    });
    assert_eq!(positions(&load(&w, Container::Glb)), TRI.to_vec());

    // Sparse over a buffer view: element 2 of the triangle moved to (0, 2, 0), u16 indices.
    let w = triangle(|w| {
        let indices = w.view(&2u16.to_le_bytes(), None);
        let values = w.view(&f32_bytes(&[[0.0, 2.0, 0.0]]), None);
        w.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": indices, "componentType": 5123}, "values": {"bufferView": values}});
        w.json["accessors"][0]["max"] = json!([1, 2, 0]);
    });
    assert_eq!(positions(&load(&w, Container::Embedded)), vec![TRI[0], TRI[1], [0.0, 2.0, 0.0]]);

    // A sparse index past the accessor's count is an error naming the accessor.
    let w = triangle(|w| {
        let indices = w.view(&[3u8, 0, 0, 0], None);
        let values = w.view(&f32_bytes(&[[0.0; 3]]), None);
        w.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": indices, "componentType": 5121}, "values": {"bufferView": values}});
    });
    let err = load_with(&w, Container::Embedded, &LoadOptions::default()).unwrap_err();
    assert!(err.contains("accessor 0") && err.contains("sparse index 0 is out of range"), "{err}");
    assert_one_line(&err);

    // Zeros are made in memory under the size cap, like a buffer.
    let w = triangle(|w| {
        let a = &mut w.json["accessors"][0];
        a.as_object_mut().unwrap().remove("bufferView");
        a["count"] = json!(1_000_000);
    });
    let small = LoadOptions { max_file_size: 1 << 20, ..LoadOptions::default() };
    let err = load_with(&w, Container::Embedded, &small).unwrap_err();
    assert!(err.contains("no buffer view") && err.contains("limit"), "{err}");
}

/// A texture whose only image is in KHR_texture_basisu or EXT_texture_webp, a texture without an
/// image, and one whose image file is missing: a warning naming each, the factors used; an error
/// under ImagePolicy::Strict (`--strict`). (ext/EXT_texture_webp/data/texture/valid.gltf.)
#[test]
fn textures_illume_cannot_use_fall_back_to_factors_with_a_warning() {
    let textured = |texture: Value, images: Value| {
        triangle(|w| {
            w.json["images"] = images;
            w.json["textures"] = json!([texture]);
            w.json["materials"] = json!([{"name": "M", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 1], "baseColorTexture": {"index": 0}}}]);
            w.json["meshes"][0]["primitives"][0]["material"] = json!(0);
        })
    };
    let cases = [
        (
            textured(json!({"name": "T", "extensions": {"KHR_texture_basisu": {"source": 0}}}), json!([{"uri": "t.ktx2"}])),
            "KTX2 (KHR_texture_basisu)",
        ),
        (
            textured(json!({"name": "T", "extensions": {"EXT_texture_webp": {"source": 0}}}), json!([{"uri": "t.webp"}])),
            "WebP (EXT_texture_webp)",
        ),
        (textured(json!({"name": "T"}), json!([])), "has no image"),
        (textured(json!({"name": "T", "source": 0}), json!([{"uri": "missing.png"}])), "missing.png"),
    ];
    for (w, why) in &cases {
        let s = load(w, Container::Embedded);
        let named: Vec<&String> =
            s.warnings.iter().filter(|l| l.contains("texture 0 'T' (baseColorTexture of material 0 'M')")).collect();
        assert_eq!(named.len(), 1, "{why}: {:?}", s.warnings);
        assert!(named[0].contains(why) && named[0].contains("factors are used"), "{why}: {}", named[0]);
        s.warnings.iter().for_each(|l| assert_one_line(l));
        assert_eq!(s.materials[0].kd.to_array(), [0.5, 0.25, 1.0], "{why}: the factors");
        let strict = LoadOptions { images: ImagePolicy::Strict, ..LoadOptions::default() };
        let err = load_with(w, Container::Embedded, &strict).unwrap_err();
        assert!(err.contains("texture 0 'T'") && err.contains(why) && err.contains("--strict"), "{why}: {err}");
        assert_one_line(&err);
    }
    // An image that is there: no line naming the texture, under either policy.
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("t.png"), gltf_writer::png(1, 1, &[255, 0, 0, 255])).expect("write");
    let w = textured(json!({"name": "T", "source": 0}), json!([{"uri": "t.png"}]));
    let path = w.write(dir.path(), "scene", Container::Embedded);
    let strict = LoadOptions { images: ImagePolicy::Strict, ..LoadOptions::default() };
    let s = scene::load_with(&path, &strict).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.iter().all(|l| !l.contains("texture 0")), "{:?}", s.warnings);
    assert_eq!(s.textures.len(), 1, "decoded");
    // A file that is there but is not an image: a warning naming it, or an error under --strict.
    std::fs::write(dir.path().join("t.png"), b"not an image").expect("write");
    let s = scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let named: Vec<&String> = s.warnings.iter().filter(|l| l.contains("texture 0 'T'")).collect();
    assert!(named.len() == 1 && named[0].contains("not PNG or JPEG") && named[0].contains("factors are used"), "{named:?}");
    assert!(s.textures.is_empty() && s.materials[0].inputs.base_color.is_none());
    let err = scene::load_with(&path, &strict).unwrap_err().to_string();
    assert!(err.contains("texture 0 'T'") && err.contains("--strict"), "{err}");
    // A texture no drawn material uses: nothing said.
    let mut w = cases[0].0.json.clone();
    w["meshes"][0]["primitives"][0].as_object_mut().unwrap().remove("material");
    let w = GltfWriter { json: w, bin: cases[0].0.bin.clone() };
    assert!(load(&w, Container::Embedded).warnings.is_empty());
}

/// base/data/buffer/data_uri (RFC 2397): a data URI without `;base64` holds percent-encoded octets.
#[test]
fn a_data_uri_that_is_not_base64_is_percent_decoded() {
    let w = triangle(|_| {});
    let mut json = w.finished_json(Container::Glb, "");
    let encoded: String = w.bin.iter().map(|b| format!("%{b:02X}")).collect();
    json["buffers"][0]["uri"] = json!(format!("data:application/gltf-buffer,{encoded}"));
    let s = load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(positions(&s), TRI.to_vec());
    // The same with base64 still reads, and a broken escape is an error naming the buffer.
    json["buffers"][0]["uri"] = json!(format!("data:application/gltf-buffer;base64,{}", base64(&w.bin)));
    assert_eq!(positions(&load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap()), TRI.to_vec());
    json["buffers"][0]["uri"] = json!("data:application/gltf-buffer,%4");
    let err = load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap_err();
    assert!(err.contains("buffer 0: bad data URI: malformed percent-encoding"), "{err}");
}

/// base/data/glb/extra_data.glb: bytes after the GLB's declared length are ignored.
#[test]
fn trailing_data_after_the_glb_chunks_is_ignored() {
    let w = triangle(|_| {});
    let json = serde_json::to_vec(&w.finished_json(Container::Glb, "")).unwrap();
    let mut bytes = glb(&json, &w.bin);
    bytes.extend_from_slice(b"trailing bytes that are not a chunk");
    assert_eq!(positions(&load_bytes(&bytes, "a.glb").unwrap_or_else(|e| panic!("{e}"))), TRI.to_vec());
    // A declared length past the end is still an error.
    let mut short = glb(&json, &w.bin);
    short.truncate(short.len() - 4);
    assert!(load_bytes(&short, "a.glb").unwrap_err().contains("more than the file holds"));
}

/// base/data/buffer/valid_placeholder and the .gltf files whose buffer has no `uri`: there is no
/// GLB chunk to name, glTF-Validator resolves no data and reports nothing; the primitives using it
/// are not drawn, with a warning.
#[test]
fn a_gltf_naming_the_glb_chunk_loads_without_those_primitives() {
    let w = triangle(|_| {});
    let mut json = w.finished_json(Container::Glb, "");
    assert!(json["buffers"][0].get("uri").is_none());
    let s = load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap_or_else(|e| panic!("{e}"));
    assert!(s.vertices.is_empty() && s.indices.is_empty());
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(s.warnings[0].contains("mesh 0 primitive 0 is not drawn") && s.warnings[0].contains("buffer 0"), "{}", s.warnings[0]);
    // The same primitive with its data in a second buffer, a data URI, is drawn.
    json["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": w.bin.len(), "uri": format!("data:;base64,{}", base64(&w.bin))}));
    json["bufferViews"].as_array_mut().unwrap().iter_mut().for_each(|v| v["buffer"] = json!(1));
    assert_eq!(positions(&load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap()), TRI.to_vec());
}

/// base/data/json/integer_written_as_float.gltf: JSON has one number type; `3.0` where an integer
/// is expected reads as 3 (and a real fraction is still an error).
#[test]
fn integers_written_as_floats_are_accepted() {
    let w = triangle(|w| {
        w.json["scene"] = json!(0.0);
        w.json["accessors"][0]["count"] = json!(3.0);
        w.json["accessors"][0]["componentType"] = json!(5126.0);
        w.json["accessors"][1]["bufferView"] = json!(1.0);
        w.json["scenes"][0]["nodes"][0] = json!(0.0);
    });
    assert_eq!(positions(&load(&w, Container::Embedded)), TRI.to_vec());
    let w = triangle(|w| w.json["accessors"][0]["count"] = json!(2.5));
    let err = load_with(&w, Container::Embedded, &LoadOptions::default()).unwrap_err();
    assert!(err.contains("malformed JSON") && err.contains("line 1"), "{err}");
}

/// ext/KHR_lights_punctual/data/light/unknown_type.gltf: a light of a type illume does not know is
/// skipped with a warning naming it; the scene's other lights stay.
#[test]
fn an_unknown_light_type_is_skipped_with_a_warning() {
    let w = triangle(|w| {
        let odd = w.light(json!({"name": "Area", "type": "area"}));
        let sun = w.light(json!({"type": "directional", "intensity": 2}));
        w.root(json!({"extensions": {"KHR_lights_punctual": {"light": odd}}}));
        w.root(json!({"extensions": {"KHR_lights_punctual": {"light": sun}}}));
    });
    let s = load(&w, Container::Embedded);
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.warnings, vec!["light 0 'Area' is skipped: its type is not point, spot or directional".to_owned()]);
    // A camera of unknown type likewise.
    let w = triangle(|w| {
        w.json["cameras"] = json!([{"type": "fisheye"}]);
        w.root(json!({"camera": 0}));
    });
    let s = load(&w, Container::Embedded);
    assert!(s.cameras.is_empty() && s.warnings.len() == 1 && s.warnings[0].contains("camera 0"), "{:?}", s.warnings);
}

/// ext/KHR_animation_pointer (`missing field node`): an animation channel whose target names no
/// node (an extension supplies it) loads; and a scene without `nodes`.
#[test]
fn channels_without_a_node_and_scenes_without_nodes_load() {
    let w = triangle(|w| {
        let times = w.view(&0f32.to_le_bytes(), None);
        let values = w.view(&f32_bytes(&[[0.0; 3]]), None);
        let input = w.push(
            "accessors",
            json!({"bufferView": times, "componentType": 5126, "count": 1, "type": "SCALAR", "min": [0], "max": [0]}),
        );
        let output = w.push("accessors", json!({"bufferView": values, "componentType": 5126, "count": 1, "type": "VEC3"}));
        w.json["animations"] = json!([{
            "channels": [{"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/0/translation"}}}}],
            "samplers": [{"input": input, "output": output}]
        }]);
        w.json["extensionsUsed"] = json!(["KHR_animation_pointer"]);
    });
    assert_eq!(positions(&load(&w, Container::Embedded)), TRI.to_vec());
    let mut w = GltfWriter::new();
    w.json["scenes"] = json!([{"name": "empty"}]);
    assert!(load(&w, Container::Embedded).vertices.is_empty());
}

/// extensionsRequired: an extension illume cannot honour is an error naming it; an extension with
/// a documented fallback, or one that is only used, loads.
#[test]
fn required_extensions_illume_cannot_honour_are_errors() {
    for (required, word) in [("KHR_draco_mesh_compression", "does not support"), ("EXT_made_up", "does not know")] {
        let w = triangle(|w| {
            w.json["extensionsUsed"] = json!([required]);
            w.json["extensionsRequired"] = json!([required]);
        });
        let err = load_with(&w, Container::Embedded, &LoadOptions::default()).unwrap_err();
        assert!(err.contains(&format!("requires extension {required}")) && err.contains(word), "{err}");
        assert_one_line(&err);
    }
    let w = triangle(|w| {
        w.json["extensionsUsed"] = json!(["KHR_texture_basisu", "EXT_made_up", "KHR_materials_unlit"]);
        w.json["extensionsRequired"] = json!(["KHR_texture_basisu"]);
        w.json["materials"] = json!([{"extensions": {"KHR_materials_unlit": {}, "EXT_made_up": {"x": 1}}}]);
    });
    assert_eq!(positions(&load(&w, Container::Embedded)), TRI.to_vec());
}

/// base/data/mesh/primitive_no_position.gltf, base/data/buffer/non_relative_uri.gltf: a primitive
/// without POSITION is not drawn (a warning); a buffer at an http: URI is an error only if used.
#[test]
fn primitives_without_position_and_unused_remote_buffers() {
    let w = triangle(|w| {
        let prim = json!({"attributes": {"NORMAL": 0}});
        w.json["meshes"][0]["primitives"].as_array_mut().unwrap().push(prim);
    });
    let s = load(&w, Container::Embedded);
    assert_eq!(positions(&s), TRI.to_vec());
    assert!(s.warnings.len() == 1 && s.warnings[0].contains("primitive 1 is not drawn: it has no POSITION"), "{:?}", s.warnings);

    let w = triangle(|_| {});
    let mut json = w.finished_json(Container::Embedded, "");
    json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 4, "uri": "http://example.com/b.bin"}));
    let bytes = serde_json::to_vec(&json).unwrap();
    assert_eq!(positions(&load_bytes(&bytes, "a.gltf").unwrap_or_else(|e| panic!("{e}"))), TRI.to_vec());
    json["bufferViews"][0]["buffer"] = json!(1);
    let err = load_bytes(&serde_json::to_vec(&json).unwrap(), "a.gltf").unwrap_err();
    assert!(err.contains("buffer 1: URI 'http://example.com/b.bin' has an unsupported scheme"), "{err}");
}

/// ext/KHR_mesh_quantization: 16-bit normalised positions.
#[test]
fn quantized_positions_are_read() {
    let w = triangle(|w| {
        let q: Vec<u8> =
            [[0u16, 0, 0, 0], [65535, 0, 0, 0], [0, 65535, 0, 0]].iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        let view = w.view(&q, Some(8));
        w.json["accessors"][0] = json!({"bufferView": view, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [65535, 65535, 0]});
        w.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        w.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    });
    assert_eq!(positions(&load(&w, Container::Glb)), TRI.to_vec());
}

/// `illume inspect`'s engine side on one file with a bit of everything.
#[test]
fn inspect_describes_what_illume_does() {
    let w = triangle(|w| {
        w.json["images"] = json!([{"uri": "t.ktx2"}, {"uri": "missing.png"}]);
        w.json["textures"] = json!([{"extensions": {"KHR_texture_basisu": {"source": 0}}}, {"source": 1}]);
        w.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}}, "alphaMode": "MASK"}]);
        w.json["meshes"][0]["primitives"][0]["material"] = json!(0);
        w.json["extensionsUsed"] = json!(["KHR_texture_basisu", "KHR_materials_unlit"]);
        let times = w.view(&[0f32, 2.5].iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>(), None);
        let values = w.view(&f32_bytes(&[[0.0; 3], [1.0; 3]]), None);
        let input = w.push("accessors", json!({"bufferView": times, "componentType": 5126, "count": 2, "type": "SCALAR"}));
        let output = w.push("accessors", json!({"bufferView": values, "componentType": 5126, "count": 2, "type": "VEC3"}));
        w.json["animations"] = json!([{"name": "Move", "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}], "samplers": [{"input": input, "output": output}]}]);
    });
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", Container::Embedded);
    let i = scene::inspect::inspect(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(i.render.loads && i.render.triangles == 1, "{:?}", i.render);
    assert_eq!((i.meshes.len(), i.meshes[0].triangles, i.meshes[0].instances), (1, 1, 1));
    use scene::inspect::TextureStatus::{Fallback, Missing};
    assert_eq!(i.textures.iter().map(|t| t.status).collect::<Vec<_>>(), vec![Fallback, Missing]);
    assert!(i.textures[1].detail.contains("missing.png"), "{:?}", i.textures[1]);
    assert_eq!(i.lighting, scene::inspect::NO_LIGHTS);
    assert_eq!(i.animations[0].duration, Some(2.5));
    let features: Vec<&str> = i.ignored.iter().map(|x| x.feature.as_str()).collect();
    for f in ["KHR_texture_basisu", "KHR_materials_unlit", "metallicRoughnessTexture and occlusionTexture", "animations (1)"] {
        assert!(features.contains(&f), "{f} not in {features:?}");
    }
    assert!(!features.iter().any(|f| f.contains("alphaMode")), "MASK is drawn: {features:?}");
    let m = &i.materials[0];
    assert!(m.ignored.iter().any(|x| x.starts_with("baseColorTexture (texture 0") && x.contains("factors")), "{m:?}");
    assert!(m.ignored.iter().any(|x| x.starts_with("metallicRoughnessTexture (texture 1") && x.contains("Blinn-Phong")), "{m:?}");
    assert!(m.used.iter().any(|x| x == "alphaMode MASK (cutoff 0.5)"), "{m:?}");
    // The KTX2 base colour texture; the metallic-roughness one is not read, so not named.
    assert_eq!(i.warnings.len(), 1, "{:?}", i.warnings);
    // It is serialisable for --json.
    let v = serde_json::to_value(&i).unwrap();
    assert_eq!(v["textures"][0]["status"], "fallback");
    // A file with no scene is described, not refused.
    let path = Path::new(dir.path()).join("none.gltf");
    std::fs::write(&path, br#"{"asset": {"version": "2.0"}}"#).unwrap();
    let i = scene::inspect::inspect(&path, &LoadOptions::default()).unwrap();
    assert!(!i.render.loads && i.render.error.as_deref() == Some("the file defines no scene"), "{:?}", i.render);
}
