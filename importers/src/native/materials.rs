//! Conversion and validation of the `materials` entries.

use super::raw::{
    Num, RawAlphaMode, RawChannel, RawColorSpace, RawDisplacement, RawMaterial, RawMaterialKind,
    RawTexture, RawWrap,
};
use super::{at, Ctx, Res, DEFAULT_ALBEDO};
use crate::scene::{
    AlphaMode, Channel, ColorSpace, DisplacementDesc, ImageSource, Material, MaterialModel,
    MaterialTextures, TextureRef, Wrap,
};
use glam::{Vec2, Vec3};

/// Fields every material type has.
const COMMON_FIELDS: [&str; 4] = ["double_sided", "alpha_mode", "alpha_cutoff", "displacement"];

impl Ctx {
    pub(super) fn material(&self, m: RawMaterial, loc: &str) -> Res<Material> {
        let (type_name, own): (&str, &[&str]) = match m.kind {
            RawMaterialKind::Constant => ("constant", &["color"]),
            RawMaterialKind::Matte => ("matte", &["color", "color_texture"]),
            RawMaterialKind::Plastic => (
                "plastic",
                &[
                    "color",
                    "specular_color",
                    "kd",
                    "ks",
                    "roughness",
                    "color_texture",
                ],
            ),
            RawMaterialKind::MetallicRoughness => (
                "metallic_roughness",
                &[
                    "base_color",
                    "metallic",
                    "roughness",
                    "emissive",
                    "emissive_strength",
                    "base_color_texture",
                    "metallic_roughness_texture",
                    "metallic_texture",
                    "roughness_texture",
                    "normal_texture",
                    "normal_scale",
                    "occlusion_texture",
                    "occlusion_strength",
                    "emissive_texture",
                    "opacity_texture",
                ],
            ),
        };
        let allowed: Vec<&str> = own.iter().chain(&COMMON_FIELDS).copied().collect();
        let present = [
            ("color", m.color.is_some()),
            ("specular_color", m.specular_color.is_some()),
            ("kd", m.kd.is_some()),
            ("ks", m.ks.is_some()),
            ("roughness", m.roughness.is_some()),
            ("base_color", m.base_color.is_some()),
            ("metallic", m.metallic.is_some()),
            ("emissive", m.emissive.is_some()),
            ("emissive_strength", m.emissive_strength.is_some()),
            ("color_texture", m.color_texture.is_some()),
            ("base_color_texture", m.base_color_texture.is_some()),
            (
                "metallic_roughness_texture",
                m.metallic_roughness_texture.is_some(),
            ),
            ("metallic_texture", m.metallic_texture.is_some()),
            ("roughness_texture", m.roughness_texture.is_some()),
            ("normal_texture", m.normal_texture.is_some()),
            ("normal_scale", m.normal_scale.is_some()),
            ("occlusion_texture", m.occlusion_texture.is_some()),
            ("occlusion_strength", m.occlusion_strength.is_some()),
            ("emissive_texture", m.emissive_texture.is_some()),
            ("opacity_texture", m.opacity_texture.is_some()),
        ];
        self.only_fields(&present, &allowed, type_name, "material", loc)?;
        let unit = |v: Option<Num>, default: f32, field: &str| -> Res<f32> {
            let v = v.map_or(default, |n| n.0);
            self.check(
                (0.0..=1.0).contains(&v),
                || at(loc, field),
                &format!("must be between 0 and 1, got {v}"),
            )?;
            Ok(v)
        };
        let non_negative = |v: Option<Num>, default: f32, field: &str| -> Res<f32> {
            let v = v.map_or(default, |n| n.0);
            self.check(
                v >= 0.0,
                || at(loc, field),
                &format!("must not be negative, got {v}"),
            )?;
            Ok(v)
        };
        let model = match m.kind {
            RawMaterialKind::Constant => MaterialModel::Constant {
                color: self.color(m.color, Vec3::ONE, || at(loc, "color"))?,
            },
            RawMaterialKind::Matte => MaterialModel::Matte {
                color: self.color(m.color, Vec3::splat(DEFAULT_ALBEDO), || at(loc, "color"))?,
            },
            RawMaterialKind::Plastic => {
                let roughness = m.roughness.map_or(0.1, |n| n.0);
                self.check(
                    roughness > 0.0 && roughness <= 1.0,
                    || at(loc, "roughness"),
                    &format!("must be in (0, 1], got {roughness}"),
                )?;
                MaterialModel::Plastic {
                    color: self.color(m.color, Vec3::splat(DEFAULT_ALBEDO), || at(loc, "color"))?,
                    specular_color: self
                        .color(m.specular_color, Vec3::ONE, || at(loc, "specular_color"))?,
                    kd: non_negative(m.kd, 0.5, "kd")?,
                    ks: non_negative(m.ks, 0.5, "ks")?,
                    roughness,
                }
            }
            RawMaterialKind::MetallicRoughness => MaterialModel::MetallicRoughness {
                base_color: self.color(m.base_color, Vec3::splat(DEFAULT_ALBEDO), || {
                    at(loc, "base_color")
                })?,
                metallic: unit(m.metallic, 0.0, "metallic")?,
                roughness: unit(m.roughness, 0.5, "roughness")?,
                emissive: self.color(m.emissive, Vec3::ZERO, || at(loc, "emissive"))?
                    * non_negative(m.emissive_strength, 1.0, "emissive_strength")?,
            },
        };
        let opacity = m
            .opacity
            .map_or(Vec3::ONE, |o| Vec3::new(o.0[0].0, o.0[1].0, o.0[2].0));
        self.check(
            opacity.cmpge(Vec3::ZERO).all() && opacity.cmple(Vec3::ONE).all(),
            || at(loc, "opacity"),
            "opacity components must be between 0 and 1",
        )?;
        let alpha_cutoff = unit(m.alpha_cutoff, 0.5, "alpha_cutoff")?;
        let tex = |t: Option<RawTexture>, field: &str| -> Res<Option<TextureRef>> {
            t.map(|t| self.texture(t, &at(loc, field))).transpose()
        };
        let textures = MaterialTextures {
            base_color: match m.color_texture {
                Some(t) => tex(Some(t), "color_texture")?,
                None => tex(m.base_color_texture, "base_color_texture")?,
            },
            metallic_roughness: tex(m.metallic_roughness_texture, "metallic_roughness_texture")?,
            metallic: tex(m.metallic_texture, "metallic_texture")?,
            roughness: tex(m.roughness_texture, "roughness_texture")?,
            normal: tex(m.normal_texture, "normal_texture")?,
            normal_scale: m.normal_scale.map_or(1.0, |n| n.0),
            occlusion: tex(m.occlusion_texture, "occlusion_texture")?,
            occlusion_strength: unit(m.occlusion_strength, 1.0, "occlusion_strength")?,
            emissive: tex(m.emissive_texture, "emissive_texture")?,
            opacity: tex(m.opacity_texture, "opacity_texture")?,
            specular: None,
        };
        let displacement = m
            .displacement
            .map(|d| self.displacement(d, &at(loc, "displacement")))
            .transpose()?;
        Ok(Material {
            displacement,
            name: m.name,
            model,
            opacity,
            textures,
            double_sided: m.double_sided.unwrap_or(true),
            alpha_mode: match m.alpha_mode {
                None | Some(RawAlphaMode::Opaque) => AlphaMode::Opaque,
                Some(RawAlphaMode::Mask) => AlphaMode::Mask,
                Some(RawAlphaMode::Blend) => AlphaMode::Blend,
            },
            alpha_cutoff,
        })
    }

    /// A displacement: a constant `amount` or a `texture`, scaled, offset and bounded.
    fn displacement(&self, d: RawDisplacement, loc: &str) -> Res<DisplacementDesc> {
        self.check(
            !(d.amount.is_some() && d.texture.is_some()),
            || loc.to_string(),
            "give either `amount` or `texture`, not both",
        )?;
        let bound = d
            .bound
            .ok_or_else(|| self.err(at(loc, "bound"), "the displacement bound is required"))?
            .0;
        self.check(
            bound >= 0.0,
            || at(loc, "bound"),
            &format!("must not be negative, got {bound}"),
        )?;
        Ok(DisplacementDesc {
            amount: d.amount.map_or(0.0, |n| n.0),
            texture: d
                .texture
                .map(|t| self.texture(t, &at(loc, "texture")))
                .transpose()?,
            scale: d.scale.map_or(1.0, |n| n.0),
            offset: d.offset.map_or(0.0, |n| n.0),
            bound,
        })
    }

    /// A texture reference; its path is resolved against the scene file's folder (whether the
    /// image can be read is the renderer's concern, which warns and uses the factor).
    fn texture(&self, t: RawTexture, loc: &str) -> Res<TextureRef> {
        self.check(
            !t.path.is_empty(),
            || at(loc, "path"),
            "the path must not be empty",
        )?;
        let wrap = |w: Option<RawWrap>| match w {
            None | Some(RawWrap::Repeat) => Wrap::Repeat,
            Some(RawWrap::Clamp) => Wrap::Clamp,
            Some(RawWrap::Mirror) => Wrap::Mirror,
        };
        let pair =
            |v: Option<[Num; 2]>, default: Vec2| v.map_or(default, |[a, b]| Vec2::new(a.0, b.0));
        Ok(TextureRef {
            image: ImageSource::File(self.dir.join(&t.path)),
            uv_set: t.uv_set.unwrap_or(0),
            wrap: [wrap(t.wrap_s), wrap(t.wrap_t)],
            offset: pair(t.offset, Vec2::ZERO),
            rotation: t.rotation.map_or(0.0, |r| r.0),
            scale: pair(t.scale, Vec2::ONE),
            channel: t.channel.map(|c| match c {
                RawChannel::R => Channel::R,
                RawChannel::G => Channel::G,
                RawChannel::B => Channel::B,
                RawChannel::A => Channel::A,
            }),
            color_space: t.color_space.map(|c| match c {
                RawColorSpace::Srgb => ColorSpace::Srgb,
                RawColorSpace::Linear => ColorSpace::Linear,
            }),
        })
    }
}
