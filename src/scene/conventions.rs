//! How glTF's PBR data and our `extras` map onto the classic Phong parameters.
//!
//! glTF has no Phong material, no ambient term, no polynomial attenuation and no spot exponent, so
//! this renderer reads them from `extras` (documented in `docs/scene-conventions.md`) and derives
//! sensible values from the PBR data when they are absent. Every rule lives here, in one place, so the
//! document and the code can be checked against each other.

use super::{AlphaMode, Material};
use glam::{DVec3, DVec4};
use serde_json::{Map, Value};

/// Upper bound of the specular exponent n. A perfectly smooth PBR surface (roughness 0) would give
/// n = ∞; a finite cap keeps `pow(cos, n)` well defined on the GPU and in the f64 reference.
pub const MAX_SHININESS: f64 = 1.0e6;

/// F0 of a dielectric with IOR 1.5, glTF's default specular reflectance.
pub const DIELECTRIC_F0: f64 = 0.04;

/// n = 2/α² − 2 with α = roughness²: the Blinn-Phong exponent whose lobe matches a GGX/Beckmann
/// lobe of the same α (Walter et al. 2007). Clamped to [0, MAX_SHININESS]; roughness 0 gives the max.
pub fn shininess_from_roughness(roughness: f64) -> f64 {
    let alpha = roughness * roughness;
    if alpha == 0.0 {
        return MAX_SHININESS;
    }
    (2.0 / (alpha * alpha) - 2.0).clamp(0.0, MAX_SHININESS)
}

/// The PBR-derived material: kd = base colour, ks = f0, n from roughness, ka = kd, one-sided.
pub fn material_from_pbr(base_color: DVec3, roughness: f64, f0: DVec3, name: Option<String>) -> Material {
    Material {
        name,
        ka: base_color,
        kd: base_color,
        ks: f0,
        shininess: shininess_from_roughness(roughness),
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    }
}

/// Converts glTF material `index`: PBR-derived values first, then each `extras` key
/// (`ka`, `kd`, `ks`, `shininess`) overrides its own value. `ka` absent means ka = the kd in effect;
/// `shininess` above [`MAX_SHININESS`] is clamped like the PBR-derived value. Also reads the
/// base colour factor's alpha, `alphaMode`, the emission and whether ka follows kd; the textures
/// are [`super::materials`]' (they need the file's images).
pub fn material_from_gltf(material: &gltf::Material<'_>) -> Result<Material, String> {
    let owner = label("material", material.index().unwrap_or(0), material.name());
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, alpha] = pbr.base_color_factor().map(f64::from);
    let base_color = non_negative_rgb(DVec3::new(r, g, b), &owner, "baseColorFactor")?;
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(format!("{owner}: baseColorFactor alpha must be finite and >= 0"));
    }
    let roughness = f64::from(pbr.roughness_factor());
    if !(0.0..=1.0).contains(&roughness) {
        return Err(format!("{owner}: roughnessFactor {roughness} is outside [0, 1]"));
    }
    let (factor, color) = match material.specular() {
        Some(s) => (f64::from(s.specular_factor()), DVec3::from(s.specular_color_factor().map(f64::from))),
        None => (1.0, DVec3::ONE),
    };
    if !(factor.is_finite() && factor >= 0.0) {
        return Err(format!("{owner}: KHR_materials_specular specularFactor must be finite and >= 0"));
    }
    let color = non_negative_rgb(color, &owner, "specularColorFactor")?;
    let mut m = material_from_pbr(base_color, roughness, DIELECTRIC_F0 * factor * color, material.name().map(String::from));
    m.two_sided = material.double_sided();

    m.inputs.base_color_factor = DVec4::new(r, g, b, alpha);
    m.inputs.alpha_mode = alpha_mode(material, &owner)?;
    m.emissive = emissive(material, &owner)?;

    let extras = extras_object(material.extras(), &owner)?;
    m.kd = rgb(extras.as_ref(), "kd", &owner)?.unwrap_or(m.kd);
    let ka = rgb(extras.as_ref(), "ka", &owner)?;
    // Without a `ka` extra, ka is the base colour, so a base colour texture multiplies it too.
    m.inputs.ka_follows_kd = ka.is_none();
    m.ka = ka.unwrap_or(m.kd);
    m.ks = rgb(extras.as_ref(), "ks", &owner)?.unwrap_or(m.ks);
    // Same cap as the PBR path, so no file can ask the shaders for pow(x, 1e300).
    m.shininess = non_negative(extras.as_ref(), "shininess", &owner)?.map_or(m.shininess, |n| n.min(MAX_SHININESS));
    Ok(m)
}

/// glTF `alphaMode` with its `alphaCutoff` (default 0.5, finite and >= 0).
fn alpha_mode(material: &gltf::Material<'_>, owner: &str) -> Result<AlphaMode, String> {
    Ok(match material.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        gltf::material::AlphaMode::Mask => {
            let cutoff = material.alpha_cutoff().map_or(0.5, f64::from);
            if !(cutoff.is_finite() && cutoff >= 0.0) {
                return Err(format!("{owner}: alphaCutoff must be finite and >= 0"));
            }
            AlphaMode::Mask { cutoff }
        }
    })
}

/// ke = emissiveFactor × KHR_materials_emissive_strength's `emissiveStrength` (default 1), finite in
/// f32 (what the GPU sees) and >= 0.
fn emissive(material: &gltf::Material<'_>, owner: &str) -> Result<DVec3, String> {
    let factor = non_negative_rgb(DVec3::from(material.emissive_factor().map(f64::from)), owner, "emissiveFactor")?;
    let strength = material.emissive_strength().map_or(1.0, f64::from);
    if !(strength.is_finite() && strength >= 0.0) {
        return Err(format!("{owner}: KHR_materials_emissive_strength emissiveStrength must be finite and >= 0"));
    }
    let ke = factor * strength;
    if !ke.as_vec3().is_finite() {
        return Err(format!("{owner}: emissiveFactor × emissiveStrength is not finite in f32"));
    }
    Ok(ke)
}

/// The scene-wide terms from `scenes[k].extras`: (ambient I_a, background). Both default to black.
pub fn scene_lighting(scene: &gltf::Scene<'_>) -> Result<(DVec3, DVec3), String> {
    let owner = label("scene", scene.index(), scene.name());
    let extras = extras_object(scene.extras(), &owner)?;
    let ambient = rgb(extras.as_ref(), "ambient", &owner)?.unwrap_or(DVec3::ZERO);
    let background = rgb(extras.as_ref(), "background", &owner)?.unwrap_or(DVec3::ZERO);
    Ok((ambient, background))
}

/// "material 2 'Gold'" or "material 2": how error messages (and `--explain`) name a glTF object,
/// its name made [`printable`](super::printable).
pub(crate) fn label(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind} {index} '{}'", super::printable(name)),
        None => format!("{kind} {index}"),
    }
}

/// Parses an `extras` value. Extras that are not an object are ignored rather than rejected: other
/// tools store anything there, and only our keys inside an object carry meaning for us.
pub(crate) fn extras_object(extras: &gltf::json::Extras, owner: &str) -> Result<Option<Map<String, Value>>, String> {
    let Some(raw) = extras else { return Ok(None) };
    match serde_json::from_str::<Value>(raw.get()) {
        Ok(Value::Object(map)) => Ok(Some(map)),
        Ok(_) => Ok(None),
        Err(e) => Err(format!("{owner}: extras are not valid JSON: {e}")),
    }
}

/// `extras[key]` as an array of `N` numbers ≥ 0 that are finite in f32 (what the GPU sees);
/// absent key = None, anything else = error.
pub(crate) fn non_negative_array<const N: usize>(
    extras: Option<&Map<String, Value>>,
    key: &str,
    owner: &str,
) -> Result<Option<[f64; N]>, String> {
    let Some(value) = extras.and_then(|m| m.get(key)) else { return Ok(None) };
    let bad = || format!("{owner}: extras.{key} must be an array of {N} numbers >= 0 and finite in f32, not {value}");
    let items = value.as_array().filter(|a| a.len() == N).ok_or_else(bad)?;
    let mut out = [0.0; N];
    for (slot, item) in out.iter_mut().zip(items) {
        *slot = item.as_f64().filter(|x| (*x as f32).is_finite() && *x >= 0.0).ok_or_else(bad)?;
    }
    Ok(Some(out))
}

/// `extras[key]` as a linear RGB triple.
pub(crate) fn rgb(extras: Option<&Map<String, Value>>, key: &str, owner: &str) -> Result<Option<DVec3>, String> {
    Ok(non_negative_array::<3>(extras, key, owner)?.map(DVec3::from))
}

/// `extras[key]` as one finite number ≥ 0.
pub(crate) fn non_negative(extras: Option<&Map<String, Value>>, key: &str, owner: &str) -> Result<Option<f64>, String> {
    let Some(value) = extras.and_then(|m| m.get(key)) else { return Ok(None) };
    match value.as_f64() {
        Some(x) if x.is_finite() && x >= 0.0 => Ok(Some(x)),
        _ => Err(format!("{owner}: extras.{key} must be a finite number >= 0, not {value}")),
    }
}

fn non_negative_rgb(c: DVec3, owner: &str, what: &str) -> Result<DVec3, String> {
    if !c.is_finite() || c.min_element() < 0.0 {
        return Err(format!("{owner}: {what} must be finite and >= 0"));
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(json: &str) -> gltf::Document {
        gltf::Gltf::from_slice(json.as_bytes()).map(|g| g.document).expect("test JSON is valid glTF")
    }

    fn first_material(json: &str) -> Result<Material, String> {
        let d = doc(json);
        let m = d.materials().next().expect("test JSON has a material");
        material_from_gltf(&m)
    }

    #[test]
    fn shininess_matches_the_documented_values() {
        assert!((shininess_from_roughness(0.5) - 30.0).abs() < 1e-12);
        let n = shininess_from_roughness(0.33);
        assert!((n - 166.64).abs() < 0.01, "n = {n}");
        assert_eq!(shininess_from_roughness(1.0), 0.0);
        assert_eq!(shininess_from_roughness(0.0), MAX_SHININESS);
        assert_eq!(shininess_from_roughness(1e-3), MAX_SHININESS, "clamped");
    }

    #[test]
    fn default_material_is_the_gltf_default() {
        let m = Material::default();
        assert_eq!(m.kd, DVec3::ONE);
        assert_eq!(m.ka, DVec3::ONE);
        assert_eq!(m.ks, DVec3::splat(0.04));
        assert_eq!(m.shininess, 0.0);
        assert!(!m.two_sided);
    }

    #[test]
    fn pbr_fallbacks() {
        let m = first_material(
            r#"{"asset":{"version":"2.0"},"materials":[{"name":"Red","doubleSided":true,
            "pbrMetallicRoughness":{"baseColorFactor":[0.8,0.1,0.2,1],"roughnessFactor":0.5},
            "extensions":{"KHR_materials_specular":{"specularFactor":0.5,"specularColorFactor":[1,0.5,0]}}}]}"#,
        )
        .unwrap();
        assert_eq!(m.name.as_deref(), Some("Red"));
        assert!((m.kd - DVec3::new(0.8, 0.1, 0.2)).abs().max_element() < 1e-6);
        assert_eq!(m.ka, m.kd);
        assert!((m.ks - DVec3::new(0.02, 0.01, 0.0)).abs().max_element() < 1e-9);
        assert!((m.shininess - 30.0).abs() < 1e-9);
        assert!(m.two_sided);
    }

    #[test]
    fn extras_override_each_key_independently() {
        let m = first_material(
            r#"{"asset":{"version":"2.0"},"materials":[{
            "pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"roughnessFactor":0.5},
            "extras":{"kd":[0.1,0.2,0.3],"shininess":7,"other":"ignored"}}]}"#,
        )
        .unwrap();
        assert_eq!(m.kd, DVec3::new(0.1, 0.2, 0.3));
        assert_eq!(m.ka, m.kd, "ka follows the kd in effect");
        assert_eq!(m.ks, DVec3::splat(0.04), "ks still PBR-derived");
        assert_eq!(m.shininess, 7.0);

        let m = first_material(r#"{"asset":{"version":"2.0"},"materials":[{"extras":{"ka":[0,0,0],"ks":[1,1,1]}}]}"#).unwrap();
        assert_eq!((m.ka, m.kd, m.ks, m.shininess), (DVec3::ZERO, DVec3::ONE, DVec3::ONE, 0.0));
    }

    #[test]
    fn bad_extras_are_one_line_errors_naming_material_and_key() {
        for (extras, key) in [
            (r#"{"ks":"red"}"#, "extras.ks"),
            (r#"{"kd":[1,2]}"#, "extras.kd"),
            (r#"{"ka":[1,-1,0]}"#, "extras.ka"),
            // Finite in f64, +Inf in f32: named as kd (ka, derived from it, is not in the file).
            (r#"{"kd":[1e39,0,0]}"#, "extras.kd"),
            (r#"{"shininess":-1}"#, "extras.shininess"),
            (r#"{"shininess":"shiny"}"#, "extras.shininess"),
        ] {
            let json = format!(r#"{{"asset":{{"version":"2.0"}},"materials":[{{"name":"M","extras":{extras}}}]}}"#);
            let err = first_material(&json).unwrap_err();
            assert!(err.starts_with("material 0 'M': ") && err.contains(key), "{err}");
            assert!(!err.contains('\n'), "{err}");
        }
    }
}
