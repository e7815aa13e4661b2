//! Case text → [`Case`]: the raw structs of [`super::raw`] checked field group by field group,
//! each error naming the case file and the JSON path of the value, each unknown field a
//! warning.

use super::raw::{
    from_value, Extra, RawCamera, RawCase, RawDepthOfField, RawDistant, RawExpect, RawMotionBlur,
    RawPoint, RawSpot, RawTolerance, RawTurntable,
};
use super::{
    Case, CaseAnimation, CaseCamera, CaseFilter, CaseMaterials, DepthOfField, MotionBlur,
    Subdivision, Tolerance, Turntable, DEFAULT_SENSOR_HEIGHT_MM, FORMAT,
};
use crate::scene::{spot_blend_from_cone, Light};
use crate::ImportError;
use glam::Vec3;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::fmt::Display;
use std::path::Path;

/// Parses case text as if it had been read from `path` (messages name `path`, the scene
/// resolves against its folder). It exists for tests and tools that build cases in memory.
pub fn parse_case(text: &str, path: &Path) -> Result<Case, ImportError> {
    let mut p = Parser {
        path,
        warnings: Vec::new(),
    };
    let raw = p.raw_case(text)?;
    p.unknown("", &raw.extra);
    let resolution = p.resolution(raw.resolution)?;
    let camera = p.camera(&raw.camera)?;
    let lights = p.lights(&raw.lights)?;
    let materials = p.materials(raw.materials.as_deref())?;
    let background = match raw.background {
        None => [0.0; 3],
        Some(b) => p.vec3(b, "background")?.to_array(),
    };
    let animation = raw.animation.as_ref().map(|a| p.animation(a)).transpose()?;
    if let Some(f) = raw.frame {
        p.require(f, f.is_finite(), "frame", "must be finite")?;
    }
    let motion_blur = raw.motion_blur.as_ref().map(|m| p.motion_blur(m));
    let motion_blur = motion_blur.transpose()?;
    let depth_of_field = raw.depth_of_field.as_ref().map(|d| p.depth_of_field(d));
    let depth_of_field = depth_of_field.transpose()?;
    let turntable = raw.turntable.as_ref().map(|t| p.turntable(t)).transpose()?;
    let subdivision = p.subdivision(raw.subdivision.as_deref())?;
    let filter = p.filter(raw.filter.as_deref());
    let tolerance = raw.tolerance.as_ref().map(|t| p.tolerance(t));
    let tolerance = tolerance.transpose()?.unwrap_or_default();
    let fails_until = raw.expect.as_ref().map(|e| p.fails_until(e));
    let fails_until = fails_until.transpose()?.unwrap_or_default();
    Ok(Case {
        path: path.to_path_buf(),
        name: p.name(raw.name),
        scene: path.parent().unwrap_or(Path::new("")).join(&raw.scene),
        resolution,
        camera,
        lights,
        file_lights: raw.file_lights.unwrap_or(true),
        materials,
        background,
        animation,
        frame: raw.frame,
        motion_blur,
        depth_of_field,
        turntable,
        subdivision,
        filter,
        bounces: raw.bounces.unwrap_or(0),
        reference_samples: raw.reference_samples,
        tolerance,
        fails_until,
        warnings: p.warnings,
    })
}

/// What every step of [`parse_case`] shares: the case file its messages name, and the
/// warnings gathered so far (in the order of the fields, as [`Case::warnings`] lists them).
struct Parser<'a> {
    /// The case file, for messages.
    path: &'a Path,
    /// Unknown fields and other things accepted but ignored.
    warnings: Vec<String>,
}

impl Parser<'_> {
    /// An [`ImportError::Invalid`] in the case file at `location`.
    fn invalid(&self, location: &str, message: String) -> ImportError {
        ImportError::Invalid {
            path: self.path.to_path_buf(),
            location: location.to_string(),
            message,
        }
    }

    /// Warns of every field in `extra`, named by `prefix` + its key.
    fn unknown(&mut self, prefix: &str, extra: &Extra) {
        for key in extra.keys() {
            self.warnings.push(format!(
                "{}: unknown field `{prefix}{key}` ignored",
                self.path.display()
            ));
        }
    }

    /// `value` when `ok`, else an error at `location`: "`requirement`, found `value`".
    fn require<T: Display>(
        &self,
        value: T,
        ok: bool,
        location: &str,
        requirement: &str,
    ) -> Result<T, ImportError> {
        if ok {
            Ok(value)
        } else {
            Err(self.invalid(location, format!("{requirement}, found {value}")))
        }
    }

    /// Deserialises `value` into a raw struct, errors located under `prefix`.
    fn raw<T: DeserializeOwned>(&self, value: &Value, prefix: &str) -> Result<T, ImportError> {
        from_value(value.clone(), self.path, prefix)
    }

    /// A vector of finite numbers.
    fn vec3(&self, v: [f32; 3], location: &str) -> Result<Vec3, ImportError> {
        let v = Vec3::from_array(v);
        self.require(v, v.is_finite(), location, "must be finite")
    }

    /// A finite, non-zero vector, normalised.
    fn direction(&self, v: [f32; 3], location: &str) -> Result<Vec3, ImportError> {
        let v = self.vec3(v, location)?;
        v.try_normalize()
            .ok_or_else(|| self.invalid(location, "a direction must not be zero".to_string()))
    }

    /// A finite number that is not negative.
    fn non_negative(&self, v: f32, location: &str) -> Result<f32, ImportError> {
        let ok = v.is_finite() && v >= 0.0;
        self.require(v, ok, location, "must be finite and not negative")
    }

    /// A finite number above zero.
    fn positive(&self, v: f32, location: &str) -> Result<f32, ImportError> {
        let ok = v.is_finite() && v > 0.0;
        self.require(v, ok, location, "must be finite and positive")
    }

    /// The whole text as a [`RawCase`], once `format` is known to be [`FORMAT`] (so a file
    /// of another format is named as such rather than by its first odd field).
    fn raw_case(&self, text: &str) -> Result<RawCase, ImportError> {
        let value: Value =
            serde_json::from_str(text).map_err(|e| self.invalid("top level", e.to_string()))?;
        let Value::Object(top) = &value else {
            return Err(self.invalid("top level", "a case is a JSON object".to_string()));
        };
        match top.get("format") {
            Some(Value::String(f)) if f == FORMAT => {}
            Some(other) => {
                let message = format!("expected \"{FORMAT}\", found {other}");
                return Err(self.invalid("format", message));
            }
            None => {
                let message = format!("missing: expected \"{FORMAT}\"");
                return Err(self.invalid("format", message));
            }
        }
        self.raw(&value, "")
    }

    /// The case's `name`, or the case file's stem.
    fn name(&self, name: Option<String>) -> String {
        name.unwrap_or_else(|| {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
    }

    /// `resolution`: both sizes positive.
    fn resolution(&self, resolution: [u32; 2]) -> Result<[u32; 2], ImportError> {
        if resolution[0] == 0 || resolution[1] == 0 {
            return Err(self.invalid(
                "resolution",
                format!("width and height must be positive, found {resolution:?}"),
            ));
        }
        Ok(resolution)
    }

    /// `camera`: `"file"`, `"auto"` or a camera object.
    fn camera(&mut self, camera: &Value) -> Result<CaseCamera, ImportError> {
        match camera {
            Value::String(s) if s == "file" => Ok(CaseCamera::File),
            Value::String(s) if s == "auto" => Ok(CaseCamera::Auto),
            Value::Object(_) => self.look_at(self.raw(camera, "camera")?),
            other => Err(self.invalid(
                "camera",
                format!("expected \"file\", \"auto\" or a camera object, found {other}"),
            )),
        }
    }

    /// An explicit camera: a proper view frame and a field of view, given or from the lens.
    fn look_at(&mut self, c: RawCamera) -> Result<CaseCamera, ImportError> {
        self.unknown("camera.", &c.extra);
        let eye = self.vec3(c.eye, "camera.eye")?;
        let target = self.vec3(c.target, "camera.target")?;
        let up = self.vec3(c.up, "camera.up")?;
        let view = target - eye;
        if view.length() <= 0.0 {
            let message = "eye and target are the same point".into();
            return Err(self.invalid("camera", message));
        }
        if view.normalize().cross(up).length() < 1e-6 {
            let message = "up is zero or parallel to the view direction".into();
            return Err(self.invalid("camera.up", message));
        }
        if let Some(f) = c.focal_length_mm {
            let ok = f.is_finite() && f > 0.0;
            self.require(f, ok, "camera.focal_length_mm", "must be positive")?;
        }
        let sensor = c.sensor_height_mm.unwrap_or(DEFAULT_SENSOR_HEIGHT_MM);
        let ok = sensor.is_finite() && sensor > 0.0;
        self.require(sensor, ok, "camera.sensor_height_mm", "must be positive")?;
        Ok(CaseCamera::LookAt {
            eye,
            target,
            up,
            yfov_deg: self.yfov_deg(c.yfov_deg, c.focal_length_mm, sensor)?,
            focal_length_mm: c.focal_length_mm,
        })
    }

    /// The vertical field of view: `yfov_deg` when given, else 2·atan(sensor / 2 / focal
    /// length).
    fn yfov_deg(
        &self,
        yfov_deg: Option<f32>,
        focal_length_mm: Option<f32>,
        sensor: f32,
    ) -> Result<f32, ImportError> {
        match (yfov_deg, focal_length_mm) {
            (Some(y), _) => {
                let ok = y.is_finite() && y > 0.0 && y < 180.0;
                let requirement = "must lie strictly between 0 and 180";
                self.require(y, ok, "camera.yfov_deg", requirement)
            }
            (None, Some(f)) => Ok((2.0 * (0.5 * sensor / f).atan()).to_degrees()),
            (None, None) => {
                Err(self.invalid("camera", "give `yfov_deg` or `focal_length_mm`".into()))
            }
        }
    }

    /// `lights`, in order.
    fn lights(&mut self, lights: &[Value]) -> Result<Vec<Light>, ImportError> {
        lights
            .iter()
            .enumerate()
            .map(|(i, light)| self.light(light, &format!("lights[{i}]")))
            .collect()
    }

    /// One light, by its `type`: point, distant and spot lights are the case format's own,
    /// area and dome lights are written as the scene format writes them.
    fn light(&mut self, light: &Value, loc: &str) -> Result<Light, ImportError> {
        match light.get("type").and_then(Value::as_str) {
            Some("point") => self.point_light(self.raw(light, loc)?, loc),
            Some("distant") => self.distant_light(self.raw(light, loc)?, loc),
            Some("spot") => self.spot_light(self.raw(light, loc)?, loc),
            Some("sphere" | "rect" | "disk" | "dome") => {
                crate::native::read_light(light, self.path, loc)
            }
            Some(other) => Err(self.invalid(
                &format!("{loc}.type"),
                format!(
                    "unknown light type \"{other}\": expected point, distant, spot, sphere, \
                     rect, disk or dome"
                ),
            )),
            None => Err(self.invalid(
                &format!("{loc}.type"),
                "missing: expected \"point\", \"distant\", \"spot\", \"sphere\", \"rect\", \
                 \"disk\" or \"dome\""
                    .into(),
            )),
        }
    }

    /// A point light at `loc`.
    fn point_light(&mut self, l: RawPoint, loc: &str) -> Result<Light, ImportError> {
        self.unknown(&format!("{loc}."), &l.extra);
        Ok(Light::Point {
            position: self.vec3(l.position, &format!("{loc}.position"))?,
            power_w: self.non_negative(l.power_w, &format!("{loc}.power_w"))?,
            color: self.vec3(l.color, &format!("{loc}.color"))?,
            radius: 0.0,
            shadows: l.shadows.unwrap_or(true),
        })
    }

    /// A distant light at `loc`.
    fn distant_light(&mut self, l: RawDistant, loc: &str) -> Result<Light, ImportError> {
        self.unknown(&format!("{loc}."), &l.extra);
        Ok(Light::Distant {
            direction: self.direction(l.direction, &format!("{loc}.direction"))?,
            irradiance: self.non_negative(l.irradiance, &format!("{loc}.irradiance"))?,
            color: self.vec3(l.color, &format!("{loc}.color"))?,
            shadows: l.shadows.unwrap_or(true),
        })
    }

    /// A spot light at `loc`: its cone first (`outer_deg`, then `blend` or the older
    /// `inner_deg`, read as Blender's spot_blend = 1 − inner/outer), then the rest in field
    /// order.
    fn spot_light(&mut self, l: RawSpot, loc: &str) -> Result<Light, ImportError> {
        self.unknown(&format!("{loc}."), &l.extra);
        let outer = l.outer_deg;
        let ok = outer.is_finite() && outer > 0.0 && outer <= 180.0;
        let location = format!("{loc}.outer_deg");
        self.require(outer, ok, &location, "must lie in (0, 180]")?;
        let blend = match (l.blend, l.inner_deg) {
            (Some(blend), None) => {
                let ok = (0.0..=1.0).contains(&blend);
                self.require(blend, ok, &format!("{loc}.blend"), "must lie in [0, 1]")?
            }
            (None, Some(inner)) => {
                let ok = inner.is_finite() && inner >= 0.0 && inner <= outer;
                let location = format!("{loc}.inner_deg");
                let requirement = format!("must lie in [0, outer_deg = {outer}]");
                spot_blend_from_cone(self.require(inner, ok, &location, &requirement)?, outer)
            }
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    &format!("{loc}.inner_deg"),
                    "give `blend` or the older `inner_deg`, not both".into(),
                ))
            }
            (None, None) => {
                return Err(self.invalid(
                    &format!("{loc}.blend"),
                    "missing: the spot's blend in [0, 1] (or the older `inner_deg`)".into(),
                ))
            }
        };
        Ok(Light::Spot {
            position: self.vec3(l.position, &format!("{loc}.position"))?,
            direction: self.direction(l.direction, &format!("{loc}.direction"))?,
            power_w: self.non_negative(l.power_w, &format!("{loc}.power_w"))?,
            outer_deg: outer,
            blend,
            color: self.vec3(l.color, &format!("{loc}.color"))?,
            radius: 0.0,
            shadows: l.shadows.unwrap_or(true),
        })
    }

    /// `materials`: `"file"` (the default) or `"diffuse"`.
    fn materials(&self, materials: Option<&str>) -> Result<CaseMaterials, ImportError> {
        match materials {
            None | Some("file") => Ok(CaseMaterials::File),
            Some("diffuse") => Ok(CaseMaterials::Diffuse),
            Some(other) => Err(self.invalid(
                "materials",
                format!("expected \"file\" or \"diffuse\", found \"{other}\""),
            )),
        }
    }

    /// `animation`: an index (a whole number, not negative) or a name.
    fn animation(&self, value: &Value) -> Result<CaseAnimation, ImportError> {
        if let Some(name) = value.as_str() {
            return Ok(CaseAnimation::Name(name.to_string()));
        }
        match value.as_u64().and_then(|i| usize::try_from(i).ok()) {
            Some(i) => Ok(CaseAnimation::Index(i)),
            None => Err(self.invalid(
                "animation",
                format!("expected an index (0, 1, ...) or a name, found {value}"),
            )),
        }
    }

    /// `motion_blur`: a shutter length that is not negative, placed where it sits.
    fn motion_blur(&mut self, m: &RawMotionBlur) -> Result<MotionBlur, ImportError> {
        self.unknown("motion_blur.", &m.extra);
        let len = self.non_negative(m.shutter, "motion_blur.shutter")?;
        let offsets = match m.position.as_deref() {
            None | Some("center") => [-0.5 * len, 0.5 * len],
            Some("start") => [0.0, len],
            Some("end") => [-len, 0.0],
            Some(other) => {
                return Err(self.invalid(
                    "motion_blur.position",
                    format!("expected \"start\", \"center\" or \"end\", found \"{other}\""),
                ))
            }
        };
        Ok(MotionBlur { offsets })
    }

    /// `depth_of_field`: a positive f-stop and focus distance.
    fn depth_of_field(&mut self, d: &RawDepthOfField) -> Result<DepthOfField, ImportError> {
        self.unknown("depth_of_field.", &d.extra);
        Ok(DepthOfField {
            fstop: self.positive(d.fstop, "depth_of_field.fstop")?,
            focus_distance: self.positive(d.focus_distance, "depth_of_field.focus_distance")?,
        })
    }

    /// `turntable`: a positive number of frames per turn.
    fn turntable(&mut self, t: &RawTurntable) -> Result<Turntable, ImportError> {
        self.unknown("turntable.", &t.extra);
        if t.frames == 0 {
            let message = "must be positive, found 0".into();
            return Err(self.invalid("turntable.frames", message));
        }
        Ok(Turntable { frames: t.frames })
    }

    /// `subdivision`: `"auto"` (the default), `"off"` or `"catmullClark"`.
    fn subdivision(&self, subdivision: Option<&str>) -> Result<Subdivision, ImportError> {
        match subdivision {
            None | Some("auto") => Ok(Subdivision::Auto),
            Some("off") => Ok(Subdivision::Off),
            Some("catmullClark") => Ok(Subdivision::CatmullClark),
            Some(other) => Err(self.invalid(
                "subdivision",
                format!("expected \"auto\", \"off\" or \"catmullClark\", found \"{other}\""),
            )),
        }
    }

    /// `filter`: `"box"` or Blackman-Harris; an unknown name is a warning, not an error, as
    /// the format may name filters this renderer lacks.
    fn filter(&mut self, filter: Option<&str>) -> CaseFilter {
        match filter {
            Some("box") => CaseFilter::Box,
            None | Some("blackman-harris" | "blackman_harris" | "blackmanHarris") => {
                CaseFilter::BlackmanHarris
            }
            Some(other) => {
                self.warnings.push(format!(
                    "{}: filter \"{other}\" is not known: Blackman-Harris 1.5 px is used",
                    self.path.display()
                ));
                CaseFilter::BlackmanHarris
            }
        }
    }

    /// `tolerance`: a FLIP bound that is not negative and a finite PSNR bound.
    fn tolerance(&mut self, t: &RawTolerance) -> Result<Tolerance, ImportError> {
        self.unknown("tolerance.", &t.extra);
        let flip_mean = t
            .flip_mean
            .map(|v| self.non_negative(v, "tolerance.flip_mean"));
        let psnr_db = t
            .psnr_db
            .map(|v| self.require(v, v.is_finite(), "tolerance.psnr_db", "must be finite"));
        Ok(Tolerance {
            flip_mean: flip_mean.transpose()?,
            psnr_db: psnr_db.transpose()?,
        })
    }

    /// `expect.fails_until`: feature names, none empty.
    fn fails_until(&mut self, e: &RawExpect) -> Result<Vec<String>, ImportError> {
        self.unknown("expect.", &e.extra);
        if let Some(i) = e.fails_until.iter().position(|f| f.trim().is_empty()) {
            return Err(self.invalid(
                &format!("expect.fails_until[{i}]"),
                "a feature name must not be empty".into(),
            ));
        }
        Ok(e.fails_until.clone())
    }
}
