//! Which glTF extensions illume honours, which it renders without (and what it does instead), and
//! the check of `extensionsRequired`: a file that requires an extension illume cannot honour is an
//! error naming it; an extension that is only used is never an error (the file must then render
//! acceptably without it).

/// What illume does with one extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Read and applied.
    Used,
    /// Not applied, but a required use still renders: illume does the documented fallback (and the
    /// loader warns where it matters).
    Fallback(&'static str),
    /// Not applied; a file that requires it is refused.
    Ignored(&'static str),
}

impl Support {
    /// What illume does instead ("" for [`Support::Used`]).
    pub fn instead(self) -> &'static str {
        match self {
            Support::Used => "",
            Support::Fallback(s) | Support::Ignored(s) => s,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Support::Used => "used",
            Support::Fallback(_) => "fallback",
            Support::Ignored(_) => "ignored",
        }
    }
}

/// Textures whose image may come from an extension instead of `source`.
pub const TEXTURE_SOURCES: &[(&str, &str)] =
    &[("KHR_texture_basisu", "KTX2"), ("EXT_texture_webp", "WebP"), ("EXT_texture_avif", "AVIF"), ("MSFT_texture_dds", "DDS")];

const NOT_DECODED: &str = "the image is not decoded: the material's factors are used";

/// The extensions illume knows, and what it does with each; unknown extensions are ignored (and
/// refused when required).
const KNOWN: &[(&str, Support)] = &[
    ("KHR_lights_punctual", Support::Used),
    ("KHR_materials_specular", Support::Used),
    ("KHR_mesh_quantization", Support::Used),
    ("KHR_texture_basisu", Support::Fallback(NOT_DECODED)),
    ("EXT_texture_webp", Support::Fallback(NOT_DECODED)),
    ("EXT_texture_avif", Support::Fallback(NOT_DECODED)),
    ("MSFT_texture_dds", Support::Fallback(NOT_DECODED)),
    ("KHR_texture_transform", Support::Used),
    ("KHR_materials_emissive_strength", Support::Used),
    ("KHR_materials_unlit", Support::Ignored("shaded with the lighting equation like any material")),
    ("KHR_materials_pbrSpecularGlossiness", Support::Ignored("the metallic-roughness parameters (or defaults) are used")),
    ("KHR_materials_clearcoat", Support::Ignored("no clear coat layer")),
    ("KHR_materials_sheen", Support::Ignored("no sheen")),
    ("KHR_materials_transmission", Support::Ignored("drawn opaque")),
    ("KHR_materials_volume", Support::Ignored("drawn opaque")),
    ("KHR_materials_ior", Support::Ignored("ks from the default F0 = 0.04")),
    ("KHR_materials_iridescence", Support::Ignored("no iridescence")),
    ("KHR_materials_anisotropy", Support::Ignored("an isotropic highlight")),
    ("KHR_materials_dispersion", Support::Ignored("no dispersion")),
    ("KHR_materials_diffuse_transmission", Support::Ignored("drawn opaque")),
    ("KHR_materials_variants", Support::Ignored("each primitive's own material")),
    (
        "KHR_animation_pointer",
        Support::Ignored("animation pointers are not applied (node, skin and morph-weight animations are, with --time)"),
    ),
    ("KHR_node_visibility", Support::Ignored("every node is drawn")),
    ("KHR_xmp_json_ld", Support::Ignored("metadata, not read")),
    ("KHR_draco_mesh_compression", Support::Ignored("the uncompressed attributes are read")),
    ("EXT_meshopt_compression", Support::Ignored("the uncompressed buffer views are read")),
    ("EXT_mesh_gpu_instancing", Support::Ignored("each node's mesh is drawn once, not instanced")),
    ("EXT_lights_image_based", Support::Ignored("no image-based light")),
    ("EXT_lights_ies", Support::Ignored("no light profile")),
];

/// What illume does with extension `name`; None for an extension it does not know.
pub fn support(name: &str) -> Option<Support> {
    KNOWN.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The first required extension illume cannot honour, as the error message; `Ok` lists the used
/// extensions it does not apply (for the debug log).
pub(crate) fn check(root: &gltf::json::Root) -> Result<Vec<String>, String> {
    let refused: Vec<&String> =
        root.extensions_required.iter().filter(|e| !matches!(support(e), Some(Support::Used | Support::Fallback(_)))).collect();
    if let Some(first) = refused.first() {
        let why = support(first).map_or("which illume does not know".to_string(), |s| {
            format!("which illume does not support (without it: {})", s.instead())
        });
        let more = match refused.len() {
            1 => String::new(),
            n => format!(
                " (and {} more: {})",
                n - 1,
                refused[1..].iter().map(|e| super::printable(e)).collect::<Vec<_>>().join(", ")
            ),
        };
        return Err(format!("the file requires extension {} (extensionsRequired), {why}{more}", super::printable(first)));
    }
    Ok(root
        .extensions_used
        .iter()
        .filter(|e| support(e) != Some(Support::Used))
        .map(|e| match support(e) {
            Some(s) => format!("{}: {}", super::printable(e), s.instead()),
            None => format!("{}: unknown to illume, ignored", super::printable(e)),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(required: &[&str], used: &[&str]) -> gltf::json::Root {
        let json = serde_json::json!({"asset": {"version": "2.0"}, "extensionsRequired": required, "extensionsUsed": used});
        gltf::json::Root::from_slice(&serde_json::to_vec(&json).unwrap()).unwrap()
    }

    #[test]
    fn required_extensions_illume_cannot_honour_are_errors_naming_them() {
        assert!(check(&root(&["KHR_lights_punctual", "KHR_texture_basisu", "KHR_materials_specular"], &[])).is_ok());
        let err = check(&root(&["KHR_draco_mesh_compression"], &[])).unwrap_err();
        assert!(err.contains("requires extension KHR_draco_mesh_compression") && err.contains("not support"), "{err}");
        let err = check(&root(&["EXT_made_up", "KHR_materials_unlit"], &[])).unwrap_err();
        assert!(
            err.contains("EXT_made_up") && err.contains("does not know") && err.contains("1 more: KHR_materials_unlit"),
            "{err}"
        );
        let used = check(&root(&[], &["KHR_materials_unlit", "EXT_made_up", "KHR_lights_punctual"])).unwrap();
        assert_eq!(used.len(), 2, "{used:?}");
        assert!(used[1].contains("unknown"), "{used:?}");
    }
}
