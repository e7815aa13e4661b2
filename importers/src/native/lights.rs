//! Conversion and validation of the `lights` entries.

use super::raw::{v3, RawLight, RawLightKind};
use super::{
    at, Ctx, Res, DEFAULT_INNER_FRACTION, DEFAULT_IRRADIANCE, DEFAULT_OUTER_DEG, DEFAULT_POWER_W,
};
use crate::scene::Light;
use glam::Vec3;

impl Ctx {
    pub(super) fn light(&self, l: RawLight, loc: &str) -> Res<Light> {
        let (type_name, allowed): (&str, &[&str]) = match l.kind {
            RawLightKind::Point => ("point", &["position", "power_w", "color"]),
            RawLightKind::Spot => (
                "spot",
                &[
                    "position",
                    "direction",
                    "power_w",
                    "outer_deg",
                    "inner_deg",
                    "color",
                ],
            ),
            RawLightKind::Distant => ("distant", &["direction", "irradiance", "color"]),
        };
        let present = [
            ("position", l.position.is_some()),
            ("direction", l.direction.is_some()),
            ("power_w", l.power_w.is_some()),
            ("irradiance", l.irradiance.is_some()),
            ("outer_deg", l.outer_deg.is_some()),
            ("inner_deg", l.inner_deg.is_some()),
            ("color", l.color.is_some()),
        ];
        self.only_fields(&present, allowed, type_name, "light", loc)?;
        let color = self.color(l.color, Vec3::ONE, || at(loc, "color"))?;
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
        Ok(match l.kind {
            RawLightKind::Point => Light::Point {
                position: position(self)?,
                power_w: power(self)?,
                color,
            },
            RawLightKind::Spot => {
                let outer_deg = l.outer_deg.map_or(DEFAULT_OUTER_DEG, |n| n.0);
                self.check(
                    outer_deg > 0.0 && outer_deg <= 90.0,
                    || at(loc, "outer_deg"),
                    &format!("the cone half-angle must be in (0, 90] degrees, got {outer_deg}"),
                )?;
                let inner_deg = l
                    .inner_deg
                    .map_or(outer_deg * DEFAULT_INNER_FRACTION, |n| n.0);
                self.check(
                    (0.0..=outer_deg).contains(&inner_deg),
                    || at(loc, "inner_deg"),
                    &format!("must be in [0, outer_deg = {outer_deg}] degrees, got {inner_deg}"),
                )?;
                Light::Spot {
                    position: position(self)?,
                    direction: direction(self)?,
                    power_w: power(self)?,
                    outer_deg,
                    inner_deg,
                    color,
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
                }
            }
        })
    }
}
