//! Conversion and validation of transforms: single matrices and their time samples.

use super::raw::{v3, RawTransform};
use super::{at, idx, Ctx, Res};
use crate::scene::{TimeSample, TimeSamples};
use glam::{Mat4, Quat, Vec3};

impl Ctx {
    pub(super) fn transform_samples(
        &self,
        single: Option<RawTransform>,
        samples: Option<Vec<RawTransform>>,
        loc: &str,
    ) -> Res<TimeSamples<Mat4>> {
        match (single, samples) {
            (Some(_), Some(_)) => Err(self.err(
                loc,
                "give either `transform` or `transform_samples`, not both",
            )),
            (None, None) => Ok(vec![TimeSample {
                time: 0.0,
                value: Mat4::IDENTITY,
            }]),
            (Some(t), None) => Ok(vec![TimeSample {
                time: 0.0,
                value: self.transform(t, &at(loc, "transform"), false)?,
            }]),
            (None, Some(list)) => {
                let sloc = at(loc, "transform_samples");
                if list.is_empty() {
                    return Err(self.err(sloc, "needs at least one sample"));
                }
                let mut out: TimeSamples<Mat4> = Vec::with_capacity(list.len());
                for (i, t) in list.into_iter().enumerate() {
                    let tloc = idx(&sloc, i);
                    let time = t.time.map(|n| n.0);
                    let value = self.transform(t, &tloc, true)?;
                    let time = time.unwrap_or_default();
                    if let Some(prev) = out.last() {
                        if time <= prev.time {
                            return Err(self.err(
                                at(&tloc, "time"),
                                format!("sample times must increase: {time} follows {}", prev.time),
                            ));
                        }
                    }
                    out.push(TimeSample { time, value });
                }
                Ok(out)
            }
        }
    }

    pub(super) fn transform(&self, t: RawTransform, loc: &str, timed: bool) -> Res<Mat4> {
        match (timed, t.time.is_some()) {
            (false, true) => {
                return Err(self.err(
                    at(loc, "time"),
                    "`time` belongs in the entries of `transform_samples`",
                ))
            }
            (true, false) => return Err(self.err(loc, "missing field `time`")),
            _ => {}
        }
        let trs = t.translation.is_some()
            || t.rotation.is_some()
            || t.rotate_deg.is_some()
            || t.scale.is_some();
        let m = if let Some(m) = t.matrix {
            if trs {
                return Err(self.err(
                    loc,
                    "give either `matrix` or translation/rotation/rotate_deg/scale, not both",
                ));
            }
            Mat4::from_cols_array(&m.map(|n| n.0))
        } else {
            let rotation = match (t.rotation, t.rotate_deg) {
                (Some(_), Some(_)) => {
                    return Err(self.err(loc, "give either `rotation` or `rotate_deg`, not both"))
                }
                (Some(q), None) => {
                    let q = Quat::from_xyzw(q[0].0, q[1].0, q[2].0, q[3].0);
                    let len = q.length();
                    self.check(
                        (len - 1.0).abs() <= 1e-3,
                        || at(loc, "rotation"),
                        &format!(
                            "a rotation quaternion [x, y, z, w] must have length 1, not {len}"
                        ),
                    )?;
                    q.normalize()
                }
                (None, Some(r)) => {
                    let axis = v3(r.axis);
                    self.check(
                        axis.length_squared() > 0.0 && axis.normalize().is_finite(),
                        || at(&at(loc, "rotate_deg"), "axis"),
                        "the rotation axis must not be zero",
                    )?;
                    Quat::from_axis_angle(axis.normalize(), r.angle.0.to_radians())
                }
                (None, None) => Quat::IDENTITY,
            };
            let translation = t.translation.map_or(Vec3::ZERO, v3);
            let scale = t.scale.map_or(Vec3::ONE, v3);
            Mat4::from_scale_rotation_translation(scale, rotation, translation)
        };
        let det = m.determinant();
        self.check(
            m.is_finite() && det.is_finite() && det != 0.0,
            || loc.to_string(),
            "the transform is singular or not finite (it must be invertible)",
        )?;
        Ok(m)
    }
}
