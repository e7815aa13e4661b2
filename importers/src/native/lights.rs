//! Conversion and validation of the `lights` entries.

use super::raw::{v3, RawLight, RawLightKind};
use super::{
    at, Ctx, Res, DEFAULT_IRRADIANCE, DEFAULT_OUTER_DEG, DEFAULT_POWER_W, DEFAULT_SPOT_BLEND,
};
use crate::scene::{spot_blend_from_cone, Light};
use glam::{Mat4, Vec3};

impl Ctx {
    pub(super) fn light(&self, l: RawLight, loc: &str) -> Res<Light> {
        let (type_name, allowed): (&str, &[&str]) = match l.kind {
            RawLightKind::Point => (
                "point",
                &["position", "power_w", "color", "radius", "shadows"],
            ),
            RawLightKind::Spot => (
                "spot",
                &[
                    "position",
                    "direction",
                    "power_w",
                    "outer_deg",
                    "blend",
                    "inner_deg",
                    "color",
                    "radius",
                    "shadows",
                ],
            ),
            RawLightKind::Distant => ("distant", &["direction", "irradiance", "color", "shadows"]),
            RawLightKind::Sphere => (
                "sphere",
                &["position", "radius", "power_w", "color", "shadows"],
            ),
            RawLightKind::Rect => (
                "rect",
                &[
                    "transform",
                    "width",
                    "height",
                    "power_w",
                    "color",
                    "shadows",
                ],
            ),
            RawLightKind::Disk => (
                "disk",
                &["transform", "radius", "power_w", "color", "shadows"],
            ),
            RawLightKind::Dome => (
                "dome",
                &["color", "strength", "texture", "transform", "shadows"],
            ),
        };
        let present = [
            ("position", l.position.is_some()),
            ("direction", l.direction.is_some()),
            ("power_w", l.power_w.is_some()),
            ("irradiance", l.irradiance.is_some()),
            ("outer_deg", l.outer_deg.is_some()),
            ("blend", l.blend.is_some()),
            ("inner_deg", l.inner_deg.is_some()),
            ("color", l.color.is_some()),
            ("radius", l.radius.is_some()),
            ("shadows", l.shadows.is_some()),
            ("transform", l.transform.is_some()),
            ("width", l.width.is_some()),
            ("height", l.height.is_some()),
            ("strength", l.strength.is_some()),
            ("texture", l.texture.is_some()),
        ];
        self.only_fields(&present, allowed, type_name, "light", loc)?;
        let color = self.color(l.color, Vec3::ONE, || at(loc, "color"))?;
        let shadows = l.shadows.unwrap_or(true);
        let position = |s: &Self| -> Res<Vec3> {
            l.position
                .map(v3)
                .ok_or_else(|| s.err(loc, format!("missing field `position` ({type_name} light)")))
        };
        let direction = |s: &Self| -> Res<Vec3> {
            let d = l.direction.map(v3).ok_or_else(|| {
                s.err(
                    loc,
                    format!("missing field `direction` ({type_name} light)"),
                )
            })?;
            s.check(
                d.length_squared() > 0.0,
                || at(loc, "direction"),
                "the direction must not be zero",
            )?;
            Ok(d)
        };
        let power = |s: &Self| -> Res<f32> {
            let p = l.power_w.map_or(DEFAULT_POWER_W, |n| n.0);
            s.check(p >= 0.0, || at(loc, "power_w"), "must not be negative")?;
            Ok(p)
        };
        // A size: finite, at least `min` (0 for radii that may vanish) and `default` when absent.
        let size = |s: &Self, v: Option<super::raw::Num>, field: &str, default: f32, positive| {
            let x = v.map_or(default, |n| n.0);
            let ok = x.is_finite() && if positive { x > 0.0 } else { x >= 0.0 };
            let want = if positive { "positive" } else { "≥ 0" };
            s.check(ok, || at(loc, field), &format!("must be {want}, got {x}"))?;
            Ok::<f32, crate::ImportError>(x)
        };
        let transform = match l.transform {
            None => Mat4::IDENTITY,
            Some(t) => self.transform(t, &at(loc, "transform"), false)?,
        };
        Ok(match l.kind {
            RawLightKind::Point => Light::Point {
                position: position(self)?,
                power_w: power(self)?,
                color,
                radius: size(self, l.radius, "radius", 0.0, false)?,
                shadows,
            },
            RawLightKind::Sphere => Light::Point {
                position: position(self)?,
                power_w: power(self)?,
                color,
                radius: size(self, l.radius, "radius", DEFAULT_SPHERE_RADIUS, false)?,
                shadows,
            },
            RawLightKind::Spot => {
                let outer_deg = l.outer_deg.map_or(DEFAULT_OUTER_DEG, |n| n.0);
                self.check(
                    outer_deg > 0.0 && outer_deg <= 90.0,
                    || at(loc, "outer_deg"),
                    &format!("the cone half-angle must be in (0, 90] degrees, got {outer_deg}"),
                )?;
                let blend = match (l.blend, l.inner_deg) {
                    (Some(_), Some(_)) => {
                        return Err(self.err(
                            at(loc, "inner_deg"),
                            "give `blend` or the older `inner_deg`, not both",
                        ))
                    }
                    (Some(b), None) => {
                        self.check(
                            (0.0..=1.0).contains(&b.0),
                            || at(loc, "blend"),
                            &format!("must be in [0, 1], got {}", b.0),
                        )?;
                        b.0
                    }
                    (None, Some(inner)) => {
                        self.check(
                            (0.0..=outer_deg).contains(&inner.0),
                            || at(loc, "inner_deg"),
                            &format!(
                                "must be in [0, outer_deg = {outer_deg}] degrees, got {}",
                                inner.0
                            ),
                        )?;
                        spot_blend_from_cone(inner.0, outer_deg)
                    }
                    (None, None) => DEFAULT_SPOT_BLEND,
                };
                Light::Spot {
                    position: position(self)?,
                    direction: direction(self)?,
                    power_w: power(self)?,
                    outer_deg,
                    blend,
                    color,
                    radius: size(self, l.radius, "radius", 0.0, false)?,
                    shadows,
                }
            }
            RawLightKind::Distant => {
                let irradiance = l.irradiance.map_or(DEFAULT_IRRADIANCE, |n| n.0);
                self.check(
                    irradiance >= 0.0,
                    || at(loc, "irradiance"),
                    "must not be negative",
                )?;
                Light::Distant {
                    direction: direction(self)?,
                    irradiance,
                    color,
                    shadows,
                }
            }
            RawLightKind::Rect => Light::Rect {
                transform,
                width: size(self, l.width, "width", 1.0, true)?,
                height: size(self, l.height, "height", 1.0, true)?,
                power_w: power(self)?,
                color,
                shadows,
            },
            RawLightKind::Disk => Light::Disk {
                transform,
                radius: size(self, l.radius, "radius", DEFAULT_DISK_RADIUS, true)?,
                power_w: power(self)?,
                color,
                shadows,
            },
            RawLightKind::Dome => {
                let strength = l.strength.map_or(1.0, |n| n.0);
                self.check(
                    strength.is_finite() && strength >= 0.0,
                    || at(loc, "strength"),
                    "must not be negative",
                )?;
                let texture = match &l.texture {
                    None => None,
                    Some(p) if p.is_empty() => {
                        return Err(self.err(at(loc, "texture"), "the path must not be empty"))
                    }
                    Some(p) => {
                        // The renderer decodes it; a device or a file past the image limit is
                        // refused here, before anything opens it (a missing file is the
                        // renderer's error, naming it).
                        let path = self.dir.join(p);
                        match crate::files::check_bounded(&path, crate::files::Kind::Image) {
                            Err(crate::ImportError::Io { source, .. })
                                if source.kind() != std::io::ErrorKind::NotFound =>
                            {
                                return Err(self.err(at(loc, "texture"), format!("`{p}`: {source}")))
                            }
                            _ => Some(path),
                        }
                    }
                };
                Light::Dome {
                    color,
                    strength,
                    texture,
                    transform,
                    shadows,
                }
            }
        })
    }
}

/// Radius of a `sphere` light that gives none, in metres (USD SphereLight's 0.5 scaled to
/// Blender's 0.1 default point radius).
pub const DEFAULT_SPHERE_RADIUS: f32 = 0.1;
/// Radius of a `disk` light that gives none, in metres (Blender's default 1 m disk diameter).
pub const DEFAULT_DISK_RADIUS: f32 = 0.5;
