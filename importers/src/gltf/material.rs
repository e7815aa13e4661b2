//! Materials: a glTF metallic-roughness material as a scene material.

use glam::Vec3;

use crate::scene::{Material, MaterialModel};

/// A glTF material as a metallic-roughness material; the texture kinds it uses are added to
/// `texture_kinds` (once each).
pub(super) fn convert_material(
    m: &gltf::Material,
    texture_kinds: &mut Vec<&'static str>,
) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let mut note = |kind: &'static str, used: bool| {
        if used && !texture_kinds.contains(&kind) {
            texture_kinds.push(kind);
        }
    };
    note("baseColorTexture", pbr.base_color_texture().is_some());
    note(
        "metallicRoughnessTexture",
        pbr.metallic_roughness_texture().is_some(),
    );
    note("normalTexture", m.normal_texture().is_some());
    note("occlusionTexture", m.occlusion_texture().is_some());
    note("emissiveTexture", m.emissive_texture().is_some());
    let [r, g, b, a] = pbr.base_color_factor();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let opacity = match m.alpha_mode() {
        gltf::material::AlphaMode::Blend => a,
        _ => 1.0,
    };
    Material {
        name: m.name().map_or_else(
            || format!("material{}", m.index().unwrap_or(0)),
            str::to_string,
        ),
        model: MaterialModel::MetallicRoughness {
            base_color: Vec3::new(r, g, b),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            emissive: Vec3::from(m.emissive_factor()) * strength,
        },
        opacity: Vec3::splat(opacity),
    }
}
