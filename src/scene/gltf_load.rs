//! Loading a glTF 2.0 file (`.gltf` with embedded or external buffers, or `.glb`) into a flat,
//! validated [`Scene`].
//!
//! The `gltf` crate deserialises the JSON and checks its schema (references, enums, required
//! fields); the GLB container, the buffers and everything past the schema are read here, because
//! `gltf::import` and its `Reader` trust the file: a GLB header with a length below 12 underflows, a
//! buffer URI with bad percent-encoding hits an `unwrap`, an accessor larger than its buffer view
//! panics on slicing, and even the schema validation indexes `accessors` with an unchecked POSITION
//! reference. So this module pre-checks that reference, reads the container and the buffers itself,
//! and [`super::accessors`] checks every byte range before reading it. Nothing from the file can
//! panic (no `catch_unwind` needed; fuzzed with mutated JSON and GLB bytes); every problem becomes
//! one line naming the object at fault.
//!
//! Where glTF-Validator accepts what the `gltf` crate refuses, [`super::lenient`] repairs or
//! tolerates it; what is drawn differently from the file (a skipped light, a texture's factors)
//! is a line in [`Scene::warnings`].

use super::animation::Pose;
use super::conventions::{label, material_from_gltf, scene_lighting};
use super::files::{read_capped, Buffers, LoadOptions};
use super::materials::{resolve, Outcome, TextureTable};
use super::meshes::{append_mesh, Target};
use super::{budgets, cameras, extensions, glb, lenient, lights, validate, Material, Scene};
use crate::error::{Error, Result};
use glam::{DMat4, DQuat, DVec3};
use gltf::json::mesh::Semantic;
use gltf::json::validation::{Checked, Validate};
use std::path::Path;

/// Loads and flattens the default scene of a glTF file (scene 0 when the file names no default),
/// with the default [`LoadOptions`] (external files only inside the scene's folder, 2 GiB cap).
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with explicit options (path policy, size cap).
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene> {
    let bytes = read_scene_file(path, options)?;
    load_inner(&bytes, scene_folder(path), options, &mut 0).map_err(|message| Error::scene(path, message))
}

/// The scene file's bytes under the size cap and the regular-file rule.
pub(crate) fn read_scene_file(path: &Path, options: &LoadOptions) -> Result<Vec<u8>> {
    read_capped(path, options.max_file_size).map_err(|e| Error::scene(path, format!("cannot read file: {e}")))
}

/// The folder a scene file's relative URIs are resolved in.
pub(crate) fn scene_folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Loads a scene from the bytes of a `.gltf` or `.glb` file whose external files are resolved in
/// `folder` (what the fuzz target drives: every input is an `Err` or a valid scene, never a panic).
pub fn load_from_slice(bytes: &[u8], folder: &Path, options: &LoadOptions) -> Result<Scene> {
    load_inner(bytes, folder, options, &mut 0).map_err(|message| Error::scene(folder, message))
}

/// The loader; `reads` receives how many external files were read.
fn load_inner(bytes: &[u8], folder: &Path, options: &LoadOptions, reads: &mut usize) -> Result<Scene, String> {
    let (document, buffers) = open(bytes, folder, options)?;
    let result = build(&document, &buffers, options);
    *reads = buffers.reads.get();
    result
}

/// Parses a file and resolves (but does not read) its buffers.
pub(crate) fn open(bytes: &[u8], folder: &Path, options: &LoadOptions) -> Result<(gltf::Document, Buffers), String> {
    let Parsed { document, blob, glb, notes } = parse(bytes)?;
    for note in notes {
        log::debug!("read leniently: {note}");
    }
    let buffers = Buffers::new(&document, folder, blob, glb, options)?;
    Ok((document, buffers))
}

/// The flattened, validated scene of a parsed document.
pub(crate) fn build(document: &gltf::Document, buffers: &Buffers, options: &LoadOptions) -> Result<Scene, String> {
    build_with_outcomes(document, buffers, options, &mut Vec::new())
}

/// [`build`], also saying what became of each glTF texture a drawn material uses (`outcomes[t]`,
/// None for the others), for `illume inspect`.
pub(crate) fn build_with_outcomes(
    document: &gltf::Document,
    buffers: &Buffers,
    options: &LoadOptions,
    outcomes: &mut Vec<Option<Outcome>>,
) -> Result<Scene, String> {
    let gltf_scene = document.default_scene().or_else(|| document.scenes().next()).ok_or("the file defines no scene")?;
    let pose = Pose::new(document, &gltf_scene, buffers, &options.time)?;

    let mut materials = document.materials().map(|m| material_from_gltf(&m)).collect::<Result<Vec<_>, _>>()?;
    let (ambient, background) = scene_lighting(&gltf_scene)?;
    let mut scene = Scene { ambient, background, ..Scene::default() };
    let mut warnings = Vec::new();
    // The materials the scene's primitives use get their textures (decoded here, before the meshes,
    // which need to know which materials read textures and normal maps).
    let (drawn, colors) = drawn_materials(document, &gltf_scene);
    // What the meshes and textures will cost, counted before either is paid.
    budgets::geometry(document, &gltf_scene, options.max_triangles)?;
    let mut table = TextureTable::new(document, buffers, options.images, options.max_texture_pixels);
    table.plan(&drawn)?;
    let root = document.as_json();
    for (m, material) in materials.iter_mut().enumerate().filter(|(m, _)| drawn[*m]) {
        resolve(&root.materials[m], m, material, &mut table)?;
    }
    let normal_maps: Vec<Option<(usize, glam::DMat3)>> =
        materials.iter().map(|m| m.inputs.normal.map(|(r, _)| (r.tex_coord as usize, r.transform))).collect();
    // Only drawn materials count: an unused MASK material does not make the scene textured.
    let surface_needed = colors || materials.iter().zip(&drawn).any(|(m, &d)| d && m.inputs.needs_surface_inputs());
    // Primitives without a material get glTF's default material, appended once after the file's own.
    let mut default_index = None;
    let mut material_index = |index: Option<usize>| match index {
        Some(i) => i as u32,
        None => *default_index.get_or_insert_with(|| {
            materials.push(Material::default());
            materials.len() as u32 - 1
        }),
    };
    let mut target = Target {
        vertices: &mut scene.vertices,
        indices: &mut scene.indices,
        meshes: &mut scene.meshes,
        material_index: &mut material_index,
        warnings: &mut warnings,
        surface: surface_needed.then_some(&mut scene.surface),
        normal_maps: &normal_maps,
    };
    flatten(document, &gltf_scene, buffers, &pose, &mut target, &mut scene.lights, &mut scene.cameras)?;
    if materials.is_empty() {
        materials.push(Material::default());
    }
    warnings.append(&mut table.warnings);
    warnings.extend(table.over_limit_warning());
    *outcomes = table.outcomes();
    scene.textures = table.finish();
    scene.materials = materials;
    scene.warnings = warnings;
    validate::validate(&scene)?;
    Ok(scene)
}

/// Which glTF materials the primitives of `scene`'s mesh nodes use, and whether any of those
/// primitives has COLOR_0 (then every vertex gets surface inputs).
fn drawn_materials(document: &gltf::Document, scene: &gltf::Scene<'_>) -> (Vec<bool>, bool) {
    let mut drawn = vec![false; document.materials().len()];
    let mut colors = false;
    let mut visited = vec![false; document.nodes().len()];
    let mut stack: Vec<gltf::Node<'_>> = scene.nodes().collect();
    while let Some(node) = stack.pop() {
        // A cycle is the traversal's error (in `flatten`); here each node is looked at once.
        if std::mem::replace(&mut visited[node.index()], true) {
            continue;
        }
        for primitive in node.mesh().iter().flat_map(|m| m.primitives()) {
            if let Some(m) = primitive.material().index() {
                drawn[m] = true;
            }
            colors |= primitive.get(&gltf::Semantic::Colors(0)).is_some();
        }
        stack.extend(node.children());
    }
    (drawn, colors)
}

/// A parsed file: the document, the GLB binary chunk, and what was read leniently.
pub(crate) struct Parsed {
    pub document: gltf::Document,
    pub blob: Option<Vec<u8>>,
    /// Whether the file is a `.glb`.
    pub glb: bool,
    /// What glTF-Validator accepts and the strict reading would not, as read (debug lines).
    pub notes: Vec<String>,
}

/// Parses JSON or GLB and checks the schema, telling apart "not glTF at all", broken JSON, a broken
/// GLB container and a well-formed file that breaks the glTF schema.
pub(crate) fn parse(bytes: &[u8]) -> Result<Parsed, String> {
    let is_glb = bytes.starts_with(b"glTF");
    let mut notes = Vec::new();
    let (json, blob) = if is_glb {
        let g = glb::split(bytes)?;
        if g.trailing > 0 {
            notes.push(format!("{} bytes after the GLB's declared length ignored", g.trailing));
        }
        (g.json, g.bin.map(<[u8]>::to_vec))
    } else {
        // A UTF-8 byte order mark is not JSON, but editors write one; glTF-Validator accepts it with a
        // warning. Skipped, as it would be by a JSON reader that decodes text.
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        if bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
            return Err("not a glTF file (neither a JSON object nor binary glTF)".into());
        }
        (bytes, None)
    };
    let root = deserialize(json, &mut notes).map_err(|e| {
        if is_glb {
            format!("malformed JSON in GLB: {e}")
        } else {
            format!("malformed JSON: {e}")
        }
    })?;
    let major = root.asset.version.split('.').next().unwrap_or_default();
    if major != "2" {
        return Err(format!("glTF version {} is not supported (only 2.x is)", super::printable(&root.asset.version)));
    }
    check_schema(&root)?;
    notes.extend(extensions::check(&root)?.into_iter().map(|e| format!("extension {e}")));
    Ok(Parsed { document: gltf::Document::from_json_without_validation(root), blob, glb: is_glb, notes })
}

/// Deserialises the JSON as it is; if that fails, once more after [`lenient::repair`]. The error
/// is the first attempt's (its line and column are the file's) unless the repair changed it.
fn deserialize(json: &[u8], notes: &mut Vec<String>) -> Result<gltf::json::Root, String> {
    let strict = match gltf::json::Root::from_slice(json) {
        Ok(root) => return Ok(root),
        Err(e) => e,
    };
    let Ok(mut value) = serde_json::from_slice::<serde_json::Value>(json) else { return Err(strict.to_string()) };
    let repaired = lenient::repair(&mut value);
    if repaired.is_empty() {
        return Err(strict.to_string());
    }
    let text = serde_json::to_vec(&value).map_err(|_| strict.to_string())?;
    match gltf::json::Root::from_slice(&text) {
        Ok(root) => {
            notes.extend(repaired);
            Ok(root)
        }
        // Positions in the repaired text are not the file's: the message alone.
        Err(e) if without_position(&e) == without_position(&strict) => Err(strict.to_string()),
        Err(e) => Err(without_position(&e)),
    }
}

/// A serde_json error's message without its " at line L column C".
fn without_position(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    text.strip_suffix(&suffix).unwrap_or(&text).to_owned()
}

/// gltf's own schema checks (references in range, required fields, known enums), less what
/// glTF-Validator accepts and illume handles where the data is used ([`lenient::tolerated`]).
fn check_schema(root: &gltf::json::Root) -> Result<(), String> {
    // gltf-json's POSITION min/max check indexes `accessors` with the POSITION reference before that
    // reference is checked, and panics when it is out of range: check those references first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&Checked::Valid(Semantic::Positions));
            if position.is_some_and(|i| i.value() >= root.accessors.len()) {
                return Err(format!("invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: Index out of range"));
            }
        }
    }
    // gltf-json does not check an animation channel's target node, and gltf's Target::node unwraps
    // it: an out-of-range node is this file's error, not a panic when the scene is posed.
    for (a, animation) in root.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            if channel.target.node.value() >= root.nodes.len() {
                return Err(format!("invalid glTF: animations[{a}].channels[{c}].target.node: Index out of range"));
            }
        }
    }
    let referenced = lenient::referenced_accessors(root);
    let mut problems = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path: &dyn Fn() -> gltf::json::Path, error| {
        let path = path();
        if !lenient::tolerated(path.as_str(), error, root, |i| referenced.get(i).copied().unwrap_or(false)) {
            problems.push(format!("{}: {error}", json_path(path.as_str())));
        }
    });
    match problems.len() {
        0 => Ok(()),
        1 => Err(format!("invalid glTF: {}", problems[0])),
        n => Err(format!("invalid glTF: {} (and {} more problems)", problems[0], n - 1)),
    }
}

/// A JSON path as the file spells it: gltf-json names extension objects after its Rust fields
/// (`khrLightsPunctual`); the file says `KHR_lights_punctual`.
fn json_path(path: &str) -> String {
    path.split('.')
        .map(|segment| {
            let (name, rest) = segment.split_at(segment.find('[').unwrap_or(segment.len()));
            let prefix =
                ["khr", "ext"].into_iter().find(|p| name.strip_prefix(p).is_some_and(|r| r.starts_with(char::is_uppercase)));
            let Some(prefix) = prefix else { return segment.to_owned() };
            let mut out = prefix.to_ascii_uppercase();
            for c in name[prefix.len()..].chars() {
                if c.is_uppercase() {
                    out.push('_');
                }
                out.extend(c.to_lowercase());
            }
            out + rest
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// Walks the scene's node trees depth-first (parents before children, children in file order),
/// composing world = parent × local in f64, and collects meshes, lights and cameras in that order.
/// An explicit stack (not recursion) so a deep hierarchy cannot overflow the thread's stack.
/// Animated nodes take their `pose`d transforms, and meshes are morphed and skinned under it (the
/// rest pose included).
fn flatten(
    document: &gltf::Document,
    scene: &gltf::Scene<'_>,
    buffers: &Buffers,
    pose: &Pose,
    target: &mut Target<'_>,
    lights_out: &mut Vec<super::Light>,
    cameras_out: &mut Vec<super::Camera>,
) -> Result<(), String> {
    let mut visited = vec![false; document.nodes().len()];
    let mut stack: Vec<(gltf::Node<'_>, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    stack.reverse(); // popped from the end: the first root comes first
    while let Some((node, parent)) = stack.pop() {
        let owner = label("node", node.index(), node.name());
        // glTF requires node hierarchies to be disjoint trees; a cycle would otherwise loop forever.
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(format!("{owner} is reached twice: node hierarchies must be trees"));
        }
        let local = match pose.local(&node) {
            Some(posed) => posed?,
            None => local_matrix(&node.transform()).ok_or_else(|| format!("{owner}: rotation quaternion has zero length"))?,
        };
        let world = parent * local;
        if !world.is_finite() {
            return Err(format!("{owner}: world transform is not finite"));
        }
        if let Some(mesh) = node.mesh() {
            let deformation = pose.deformation(&node, &mesh, &world, buffers)?;
            append_mesh(&mesh, &world, buffers, target, &deformation)?;
        }
        let root = document.as_json();
        if let Some(light) = node.light() {
            let known =
                root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map(|l| &l.lights[light.index()].type_);
            if matches!(known, Some(Checked::Valid(_))) {
                lights_out.push(lights::convert(&light, &node, &world)?);
            } else {
                let name = light.name().or(node.name());
                target.warnings.push(format!(
                    "{} is skipped: its type is not point, spot or directional",
                    label("light", light.index(), name)
                ));
            }
        }
        if let Some(camera) = node.camera() {
            let json = &root.cameras[camera.index()];
            if let Checked::Valid(kind) = json.type_ {
                // The gltf crate's `Camera::projection` unwraps the object the type names.
                use gltf::json::camera::Type;
                if matches!(
                    (kind, &json.perspective, &json.orthographic),
                    (Type::Perspective, None, _) | (Type::Orthographic, _, None)
                ) {
                    let name = node.name().or(camera.name());
                    let kind = if kind == Type::Perspective { "perspective" } else { "orthographic" };
                    return Err(format!(
                        "{} (node {}): its type is {kind} and it has no {kind} object",
                        label("camera", camera.index(), name),
                        node.index()
                    ));
                }
                cameras_out.push(cameras::convert(&camera, &node, &world)?);
            } else {
                let name = node.name().or(camera.name());
                target.warnings.push(format!(
                    "{} (node {}) is skipped: its type is not perspective or orthographic",
                    label("camera", camera.index(), name),
                    node.index()
                ));
            }
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|child| (child, world)));
    }
    Ok(())
}

/// The node's local matrix in f64: the given matrix, or T × R × S. The quaternion is normalised
/// (writers round it to f32); None if it is zero.
pub(crate) fn local_matrix(transform: &gltf::scene::Transform) -> Option<DMat4> {
    match *transform {
        gltf::scene::Transform::Matrix { matrix } => Some(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            super::animation::trs(DVec3::from(translation.map(f64::from)), q, DVec3::from(scale.map(f64::from)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_paths_name_extensions_as_the_file_does() {
        assert_eq!(json_path("extensions.khrLightsPunctual.lights[0].spot"), "extensions.KHR_lights_punctual.lights[0].spot");
        assert_eq!(json_path("materials[2].extensions.khrMaterialsSpecular"), "materials[2].extensions.KHR_materials_specular");
        assert_eq!(json_path("meshes[0].primitives[1].khr"), "meshes[0].primitives[1].khr");
        assert_eq!(json_path("accessors[3].extras"), "accessors[3].extras");
    }

    /// A one-triangle file whose buffer 0 is `file`, plus `extra` buffers naming the same file
    /// (and one unused buffer naming `unused`), each with byteLength `length`.
    fn shared_buffer_json(file: &str, extra: usize, unused: &str, length: usize) -> String {
        let mut buffers: Vec<String> = (0..=extra).map(|_| format!(r#"{{"uri":"{file}","byteLength":{length}}}"#)).collect();
        buffers.push(format!(r#"{{"uri":"{unused}","byteLength":{length}}}"#));
        // Views 1..=extra use the extra buffers, so every buffer naming `file` is used.
        let views: Vec<String> = (0..=extra).map(|b| format!(r#"{{"buffer":{b},"byteLength":36}}"#)).collect();
        let accessors: Vec<String> =
            (0..=extra).map(|v| format!(r#"{{"bufferView":{v},"componentType":5126,"count":3,"type":"VEC3"}}"#)).collect();
        let primitives: Vec<String> = (0..=extra).map(|a| format!(r#"{{"attributes":{{"POSITION":{a}}}}}"#)).collect();
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{}]}}],"accessors":[{}],"bufferViews":[{}],"buffers":[{}]}}"#,
            primitives.join(","),
            accessors.join(","),
            views.join(","),
            buffers.join(",")
        )
    }

    #[test]
    fn each_file_is_read_once_and_unused_buffers_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let triangle: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        std::fs::write(dir.path().join("mesh.bin"), &triangle).unwrap();
        // Shorter than its byteLength: reading it would be an error.
        std::fs::write(dir.path().join("unused.bin"), b"").unwrap();
        let json = shared_buffer_json("mesh.bin", 99, "unused.bin", 36);
        let mut reads = 0;
        let scene = load_inner(json.as_bytes(), dir.path(), &LoadOptions::default(), &mut reads).unwrap();
        assert_eq!(scene.triangle_count(), 100);
        assert_eq!(reads, 1, "100 buffers naming one file: one read");
        // Read when used: the short file is then an error naming the buffer, not its size.
        let json = shared_buffer_json("unused.bin", 0, "mesh.bin", 36);
        let err = load_inner(json.as_bytes(), dir.path(), &LoadOptions::default(), &mut reads).unwrap_err();
        assert!(err.starts_with("buffer 0: external buffer 'unused.bin' is shorter than the byteLength"), "{err}");
    }

    #[test]
    fn a_view_past_the_declared_byte_length_is_an_error_even_if_the_file_is_longer() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("mesh.bin"), vec![0u8; 4096]).unwrap();
        // byteLength 24 < the view's 36 bytes, although the file holds 4096.
        let json = shared_buffer_json("mesh.bin", 0, "mesh.bin", 24);
        let err = load_inner(json.as_bytes(), dir.path(), &LoadOptions::default(), &mut 0).unwrap_err();
        assert!(err.contains("buffer view 0 reaches past the end of buffer 0"), "{err}");
        assert!(!err.contains("4096"), "{err}");
    }

    #[test]
    fn declared_sizes_over_the_cap_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let json = shared_buffer_json("absent.bin", 0, "absent.bin", 3 << 30);
        let err = load_inner(json.as_bytes(), dir.path(), &LoadOptions::default(), &mut 0).unwrap_err();
        assert!(err.contains("above the 2147483648-byte limit (--max-file-size)"), "{err}");
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let json = br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}]}"#;
        assert!(parse(&[b"\xEF\xBB\xBF".as_slice(), json].concat()).is_ok());
    }

    #[test]
    fn parse_tells_the_failures_apart() {
        let err = |b: &[u8]| parse(b).err().unwrap_or_default();
        assert!(err(b"\x00\x01garbage").starts_with("not a glTF file"));
        assert!(err(b"{\"asset\": ").starts_with("malformed JSON"));
        assert!(err(b"glTF\x02\x00\x00\x00\x04\x00\x00\x00").starts_with("malformed GLB"));
        assert!(err(b"glTF").starts_with("malformed GLB"));
        let invalid = err(br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[5]}]}"#);
        assert!(invalid.starts_with("invalid glTF: scenes[0].nodes[0]"), "{invalid}");
        assert!(parse(br#" {"asset":{"version":"2.0"}}"#).is_ok());
    }
}
