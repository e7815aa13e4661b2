//! Materials: a glTF metallic-roughness material, its textures and samplers, as a scene
//! material.

use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use gltf::texture::WrappingMode;

use super::Reader;
use crate::scene::{AlphaMode, ImageSource, Material, MaterialModel, MaterialTextures};
use crate::scene::{TextureRef, Wrap};

impl Reader<'_> {
    /// A glTF material as a metallic-roughness material with its texture maps. An image that
    /// cannot be located (a bad data: URI, a buffer view out of range) is a warning naming the
    /// image and the material, and the slot keeps its factor alone.
    pub(super) fn convert_material(
        &mut self,
        m: &gltf::Material,
        buffers: &[gltf::buffer::Data],
    ) -> Material {
        let name = m.name().map_or_else(
            || format!("material{}", m.index().unwrap_or(0)),
            str::to_string,
        );
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, a] = pbr.base_color_factor();
        let strength = m.emissive_strength().unwrap_or(1.0);
        let alpha_mode = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        let mut info = |t: Option<gltf::texture::Info>| {
            let t = t?;
            let mut r = self.texture_ref(&t.texture(), t.tex_coord(), buffers, &name)?;
            if let Some(x) = t.texture_transform() {
                r.offset = Vec2::from(x.offset());
                r.rotation = x.rotation();
                r.scale = Vec2::from(x.scale());
                if let Some(set) = x.tex_coord() {
                    r.uv_set = set;
                }
            }
            Some(r)
        };
        let base_color = info(pbr.base_color_texture());
        let metallic_roughness = info(pbr.metallic_roughness_texture());
        let emissive = info(m.emissive_texture());
        let normal_info = m.normal_texture();
        let normal = normal_info
            .as_ref()
            .and_then(|t| self.texture_ref(&t.texture(), t.tex_coord(), buffers, &name));
        let occlusion_info = m.occlusion_texture();
        let occlusion = occlusion_info
            .as_ref()
            .and_then(|t| self.texture_ref(&t.texture(), t.tex_coord(), buffers, &name));
        Material {
            model: MaterialModel::MetallicRoughness {
                base_color: Vec3::new(r, g, b),
                metallic: pbr.metallic_factor(),
                roughness: pbr.roughness_factor(),
                emissive: Vec3::from(m.emissive_factor()) * strength,
            },
            opacity: Vec3::splat(if alpha_mode == AlphaMode::Opaque {
                1.0
            } else {
                a
            }),
            textures: MaterialTextures {
                base_color,
                metallic_roughness,
                normal,
                normal_scale: normal_info.as_ref().map_or(1.0, |t| t.scale()),
                occlusion,
                occlusion_strength: occlusion_info.as_ref().map_or(1.0, |t| t.strength()),
                emissive,
                ..MaterialTextures::default()
            },
            double_sided: m.double_sided(),
            alpha_mode,
            alpha_cutoff: m.alpha_cutoff().unwrap_or(0.5),
            ..Material::new(name, MaterialModel::Constant { color: Vec3::ONE })
        }
    }

    /// The image and sampler of a texture read with texture coordinate set `uv_set`.
    fn texture_ref(
        &mut self,
        texture: &gltf::Texture,
        uv_set: u32,
        buffers: &[gltf::buffer::Data],
        material: &str,
    ) -> Option<TextureRef> {
        let image = texture.source();
        let label = image
            .name()
            .map_or_else(|| format!("images[{}]", image.index()), str::to_string);
        let source = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let bytes = buffers.get(view.buffer().index()).and_then(|b| {
                    let end = view.offset().checked_add(view.length())?;
                    b.0.get(view.offset()..end)
                });
                match bytes {
                    Some(bytes) => Some(ImageSource::Embedded {
                        name: label.clone(),
                        bytes: Arc::from(bytes),
                    }),
                    None => {
                        self.warnings.push(format!(
                            "image {label} of material `{material}`: its buffer view reaches \
                             past its buffer; the material's factors are used"
                        ));
                        None
                    }
                }
            }
            gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
                match gltf::buffer::Data::from_source_and_blob(
                    gltf::buffer::Source::Uri(uri),
                    None,
                    &mut None,
                ) {
                    Ok(data) => Some(ImageSource::Embedded {
                        name: label.clone(),
                        bytes: Arc::from(data.0),
                    }),
                    Err(e) => {
                        self.warnings.push(format!(
                            "image {label} of material `{material}`: bad data: URI ({e}); the \
                             material's factors are used"
                        ));
                        None
                    }
                }
            }
            gltf::image::Source::Uri { uri, .. } => {
                let base = self.path.parent().unwrap_or(Path::new(""));
                match crate::files::confine(base, base, &percent_decode(uri), self.references) {
                    Ok(file) => Some(ImageSource::File(file)),
                    Err(e) => {
                        self.warnings.push(format!(
                            "image {label} of material `{material}`: {e}; the material's \
                             factors are used"
                        ));
                        None
                    }
                }
            }
        }?;
        let sampler = texture.sampler();
        let wrap = |w: WrappingMode| match w {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            WrappingMode::MirroredRepeat => Wrap::Mirror,
            WrappingMode::Repeat => Wrap::Repeat,
        };
        let mut r = TextureRef::new(source);
        r.uv_set = uv_set;
        r.wrap = [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())];
        Some(r)
    }
}

/// A URI's `%XX` escapes decoded (glTF URIs are percent-encoded).
pub(super) fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |k: usize| {
            bytes
                .get(k)
                .and_then(|&c| (c as char).to_digit(16))
                .map(|d| d as u8)
        };
        match (bytes[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(hi), Some(lo)) => {
                out.push(hi * 16 + lo);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::percent_decode;

    #[test]
    fn uris_are_percent_decoded() {
        assert_eq!(percent_decode("Duck%20Tex.png"), "Duck Tex.png");
        assert_eq!(percent_decode("a%2"), "a%2");
        assert_eq!(percent_decode("plain.png"), "plain.png");
    }
}
