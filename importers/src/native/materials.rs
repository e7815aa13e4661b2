//! Conversion and validation of the `materials` entries.

use super::raw::{Num, RawMaterial, RawMaterialKind};
use super::{at, Ctx, Res, DEFAULT_ALBEDO};
use crate::scene::{Material, MaterialModel};
use glam::Vec3;

impl Ctx {
    pub(super) fn material(&self, m: RawMaterial, loc: &str) -> Res<Material> {
        let (type_name, allowed): (&str, &[&str]) = match m.kind {
            RawMaterialKind::Constant => ("constant", &["color"]),
            RawMaterialKind::Matte => ("matte", &["color"]),
            RawMaterialKind::Plastic => (
                "plastic",
                &["color", "specular_color", "kd", "ks", "roughness"],
            ),
            RawMaterialKind::MetallicRoughness => (
                "metallic_roughness",
                &["base_color", "metallic", "roughness", "emissive"],
            ),
        };
        let present = [
            ("color", m.color.is_some()),
            ("specular_color", m.specular_color.is_some()),
            ("kd", m.kd.is_some()),
            ("ks", m.ks.is_some()),
            ("roughness", m.roughness.is_some()),
            ("base_color", m.base_color.is_some()),
            ("metallic", m.metallic.is_some()),
            ("emissive", m.emissive.is_some()),
        ];
        self.only_fields(&present, allowed, type_name, "material", loc)?;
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
                emissive: self.color(m.emissive, Vec3::ZERO, || at(loc, "emissive"))?,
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
        Ok(Material {
            name: m.name,
            model,
            opacity,
        })
    }
}
