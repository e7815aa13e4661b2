//! Conversion and validation of the `camera` object, including `look_at` placement.

use super::raw::{v3, RawCamera, RawCameraKind, RawLookAt};
use super::{at, Ctx, Res};
use crate::defaults;
use crate::scene::{Camera, Projection, TimeSample};
use glam::{Mat4, Vec3};

impl Ctx {
    pub(super) fn camera(&self, c: RawCamera, loc: &str) -> Res<Camera> {
        let d = defaults::default_camera();
        let kind = c.kind.unwrap_or(RawCameraKind::Perspective);
        let projection = match kind {
            RawCameraKind::Perspective => {
                if c.ymag.is_some() {
                    return Err(self.err(at(loc, "ymag"), "belongs to orthographic cameras"));
                }
                if c.film_back_mm.is_some() && c.focal_length_mm.is_none() {
                    return Err(self.err(
                        at(loc, "film_back_mm"),
                        "is used only with `focal_length_mm`",
                    ));
                }
                let yfov_deg = match (c.yfov_deg, c.focal_length_mm) {
                    (Some(_), Some(_)) => {
                        return Err(
                            self.err(loc, "give either `yfov_deg` or `focal_length_mm`, not both")
                        )
                    }
                    (Some(y), None) => y.0,
                    (None, Some(f)) => {
                        let film = c.film_back_mm.map_or([36.0, 24.0], |b| [b[0].0, b[1].0]);
                        self.check(f.0 > 0.0, || at(loc, "focal_length_mm"), "must be positive")?;
                        self.check(
                            film.iter().all(|&x| x > 0.0),
                            || at(loc, "film_back_mm"),
                            "sizes must be positive",
                        )?;
                        2.0 * (0.5 * film[1] / f.0).atan().to_degrees()
                    }
                    (None, None) => defaults::DEFAULT_YFOV_DEG,
                };
                self.check(
                    yfov_deg > 0.0 && yfov_deg < 180.0,
                    || {
                        at(
                            loc,
                            if c.yfov_deg.is_some() {
                                "yfov_deg"
                            } else {
                                "focal_length_mm"
                            },
                        )
                    },
                    &format!("the field of view must be between 0 and 180 degrees, got {yfov_deg}"),
                )?;
                Projection::Perspective { yfov_deg }
            }
            RawCameraKind::Orthographic => {
                for (present, field) in [
                    (c.yfov_deg.is_some(), "yfov_deg"),
                    (c.focal_length_mm.is_some(), "focal_length_mm"),
                    (c.film_back_mm.is_some(), "film_back_mm"),
                ] {
                    if present {
                        return Err(self.err(at(loc, field), "belongs to perspective cameras"));
                    }
                }
                let ymag = c.ymag.map_or(1.0, |y| y.0);
                self.check(ymag > 0.0, || at(loc, "ymag"), "must be positive")?;
                Projection::Orthographic { ymag }
            }
        };
        let near = c.near.map_or(d.near, |n| n.0);
        let far = c.far.map_or(d.far, |n| n.0);
        self.check(
            near > 0.0,
            || at(loc, "near"),
            &format!("must be positive, got {near}"),
        )?;
        self.check(
            far > near,
            || at(loc, "far"),
            &format!("must be greater than near ({near}), got {far}"),
        )?;
        let camera_to_world = match c.look_at {
            Some(l) => {
                if c.transform.is_some() || c.transform_samples.is_some() {
                    return Err(self.err(
                        loc,
                        "give one of `look_at`, `transform` and `transform_samples`",
                    ));
                }
                vec![TimeSample {
                    time: 0.0,
                    value: self.look_at(l, &at(loc, "look_at"))?,
                }]
            }
            None => self.transform_samples(c.transform, c.transform_samples, loc)?,
        };
        if let Some(f) = c.fstop {
            self.check(f.0 > 0.0, || at(loc, "fstop"), "must be positive")?;
        }
        if let Some(f) = c.focus_distance {
            self.check(f.0 > 0.0, || at(loc, "focus_distance"), "must be positive")?;
        }
        let shutter = c
            .shutter
            .map_or(self.shutter.unwrap_or(d.shutter), |s| [s[0].0, s[1].0]);
        self.check(
            shutter[1] >= shutter[0],
            || at(loc, "shutter"),
            &format!("the close time must not be before the open time, got {shutter:?}"),
        )?;
        Ok(Camera {
            projection,
            near,
            far,
            camera_to_world,
            fstop: c.fstop.map(|n| n.0),
            focus_distance: c.focus_distance.map(|n| n.0),
            focal_length_mm: c.focal_length_mm.map(|n| n.0),
            shutter,
        })
    }

    pub(super) fn look_at(&self, l: RawLookAt, loc: &str) -> Res<Mat4> {
        let eye = v3(l.eye);
        let target = v3(l.target);
        let up = l.up.map_or(Vec3::Y, v3);
        let forward = target - eye;
        self.check(
            forward.length_squared() > 0.0,
            || at(loc, "target"),
            "the target must differ from the eye",
        )?;
        self.check(
            forward.normalize().cross(up).length_squared() > 1e-12,
            || at(loc, "up"),
            "the up vector must not be zero or parallel to the view direction",
        )?;
        let m = glam::camera::rh::view::look_at_mat4(eye, target, up.normalize()).inverse();
        self.check(
            m.is_finite(),
            || loc.to_string(),
            "the view cannot be built from these points",
        )?;
        Ok(m)
    }
}
