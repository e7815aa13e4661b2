//! Conversion and validation of the `options` object: render options, pixel filter and outputs.

use super::raw::{RawFilter, RawFilterKind, RawInterpolation, RawOptions, RawOutput};
use super::{at, idx, Ctx, Res};
use crate::files::References;
use crate::scene::crop::crop_window_pixels;
use crate::scene::limits::check_options;
use crate::scene::{
    ExrCompression, FilterKind, Options, Output, PixelFilter, ShadingInterpolation,
};

impl Ctx {
    /// The `options` object at `loc`, with defaults filled in and every value checked against
    /// the limits of [`check_options`] (errors at `loc`'s field).
    pub(super) fn options(&self, o: RawOptions, loc: &str) -> Res<Options> {
        let d = Options::default();
        let pixel_filter = match o.pixel_filter {
            None => d.pixel_filter,
            Some(f) => self.filter(f)?,
        };
        let shading_interpolation = match o.shading_interpolation {
            None => d.shading_interpolation,
            Some(RawInterpolation::Smooth) => ShadingInterpolation::Smooth,
            Some(RawInterpolation::Constant) => ShadingInterpolation::Constant,
        };
        let outputs = o
            .outputs
            .unwrap_or_default()
            .into_iter()
            .enumerate()
            .map(|(i, out)| self.output(out, &idx(&at(loc, "outputs"), i)))
            .collect::<Res<Vec<_>>>()?;
        let resolution = o.resolution.unwrap_or(d.resolution);
        let crop_window = o
            .crop_window
            .map(|corners| {
                let corners = corners.map(|n| n.to_string());
                crop_window_pixels(&corners, resolution).map_err(|e| {
                    self.err(
                        at(loc, "crop_window"),
                        format!("{e}, got {}", corners.join(" ")),
                    )
                })
            })
            .transpose()?;
        let options = Options {
            resolution,
            pixel_samples: o.pixel_samples.map_or(d.pixel_samples, |s| s.0),
            shading_rate: o.shading_rate.map_or(d.shading_rate, |n| n.0),
            motion_factor: o.motion_factor.map_or(d.motion_factor, |n| n.0),
            time_intervals: o.time_intervals.unwrap_or(d.time_intervals),
            bucket_size: o.bucket_size.unwrap_or(d.bucket_size),
            max_grid_size: o.max_grid_size.unwrap_or(d.max_grid_size),
            eye_split_limit: o.eye_split_limit.unwrap_or(d.eye_split_limit),
            pixel_filter,
            shading_interpolation,
            background: o
                .background
                .map_or(d.background, |b| [b[0].0, b[1].0, b[2].0]),
            seed: o.seed.unwrap_or(d.seed),
            light_samples: o.light_samples.unwrap_or(d.light_samples),
            opacity_threshold: o.opacity_threshold.map_or(d.opacity_threshold, |n| n.0),
            crop_window,
            outputs,
        };
        check_options(&options)
            .map_err(|e| self.err(at(loc, e.field), format!("{}, got {}", e.rule, e.value)))?;
        Ok(options)
    }

    /// A `pixel_filter` object: its shape, and its width (the shape's default when absent).
    pub(super) fn filter(&self, f: RawFilter) -> Res<PixelFilter> {
        let kind = match f.kind.unwrap_or(RawFilterKind::Gaussian) {
            RawFilterKind::Box => FilterKind::Box,
            RawFilterKind::Triangle => FilterKind::Triangle,
            RawFilterKind::Gaussian => FilterKind::Gaussian,
            RawFilterKind::CatmullRom => FilterKind::CatmullRom,
            RawFilterKind::Mitchell => FilterKind::Mitchell,
            RawFilterKind::BlackmanHarris => FilterKind::BlackmanHarris,
        };
        let width = match f.width {
            Some(w) => [w.0[0].0, w.0[1].0],
            None => [kind.default_width(); 2],
        };
        Ok(PixelFilter { kind, width })
    }

    /// One entry of `outputs`: its path (against the scene's folder), format and AOVs.
    pub(super) fn output(&self, o: RawOutput, loc: &str) -> Res<Output> {
        if o.path.is_empty() {
            return Err(self.err(at(loc, "path"), "an output path must not be empty"));
        }
        // Outputs stay inside the scene's folder: the command line's -o writes elsewhere.
        let path = crate::files::confine(&self.dir, &self.dir, &o.path, References::Confined)
            .map_err(|_| {
                self.err(
                    at(loc, "path"),
                    format!(
                        "`{}` is outside the scene's folder: a scene writes its outputs only \
                         inside its folder (-o on the command line writes anywhere)",
                        o.path
                    ),
                )
            })?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let exr = match ext.as_deref() {
            Some("exr") => true,
            Some("png") => false,
            _ => {
                return Err(self.err(
                    at(loc, "path"),
                    format!("`{}`: the extension must be .exr or .png", o.path),
                ))
            }
        };
        for (i, aov) in o.aovs.iter().enumerate() {
            let aloc = || idx(&at(loc, "aovs"), i);
            if aov != "Z" && aov != "N" {
                return Err(self.err(
                    aloc(),
                    format!("unknown AOV `{aov}`; the AOVs are \"Z\" and \"N\""),
                ));
            }
            if o.aovs[..i].contains(aov) {
                return Err(self.err(aloc(), format!("AOV `{aov}` is listed twice")));
            }
            if !exr {
                return Err(self.err(aloc(), "AOVs need an .exr output"));
            }
        }
        let compression = match o.compression.as_deref() {
            None => ExrCompression::default(),
            Some(_) if !exr => {
                return Err(self.err(at(loc, "compression"), "compression needs an .exr output"))
            }
            Some(name) => ExrCompression::named(name).ok_or_else(|| {
                self.err(
                    at(loc, "compression"),
                    format!(
                        "unknown compression `{name}`; the compressions are {}",
                        ExrCompression::names()
                    ),
                )
            })?,
        };
        Ok(Output {
            path,
            aovs: o.aovs,
            half_float: o.half_float,
            compression,
        })
    }
}
