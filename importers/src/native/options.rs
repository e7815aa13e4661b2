//! Conversion and validation of the `options` object: render options, pixel filter and outputs.

use super::raw::{RawFilter, RawFilterKind, RawInterpolation, RawOptions, RawOutput};
use super::{
    at, default_filter_width, idx, Ctx, Res, MAX_BUCKET_SIZE, MAX_EYE_SPLIT_LIMIT,
    MAX_FILTER_WIDTH, MAX_GRID_SIZE, MAX_LIGHT_SAMPLES, MAX_PIXEL_SAMPLES, MAX_RESOLUTION,
};
use crate::scene::{FilterKind, Options, Output, PixelFilter, ShadingInterpolation};

impl Ctx {
    pub(super) fn options(&self, o: RawOptions, loc: &str) -> Res<Options> {
        let d = Options::default();
        let resolution = o.resolution.unwrap_or(d.resolution);
        self.check(
            resolution
                .iter()
                .all(|&r| (1..=MAX_RESOLUTION).contains(&r)),
            || at(loc, "resolution"),
            &format!("each side must be 1 to {MAX_RESOLUTION} pixels, got {resolution:?}"),
        )?;
        let pixel_samples = o.pixel_samples.map_or(d.pixel_samples, |s| s.0);
        self.check(
            pixel_samples
                .iter()
                .all(|&s| (1..=MAX_PIXEL_SAMPLES).contains(&s)),
            || at(loc, "pixel_samples"),
            &format!("must be 1 to {MAX_PIXEL_SAMPLES} per axis, got {pixel_samples:?}"),
        )?;
        let shading_rate = o.shading_rate.map_or(d.shading_rate, |n| n.0);
        self.check(
            shading_rate > 0.0,
            || at(loc, "shading_rate"),
            &format!("must be positive, got {shading_rate}"),
        )?;
        let bucket_size = o.bucket_size.unwrap_or(d.bucket_size);
        self.check(
            (1..=MAX_BUCKET_SIZE).contains(&bucket_size),
            || at(loc, "bucket_size"),
            &format!("must be 1 to {MAX_BUCKET_SIZE} pixels, got {bucket_size}"),
        )?;
        let max_grid_size = o.max_grid_size.unwrap_or(d.max_grid_size);
        self.check(
            (1..=MAX_GRID_SIZE).contains(&max_grid_size),
            || at(loc, "max_grid_size"),
            &format!("must be 1 to {MAX_GRID_SIZE} micropolygons, got {max_grid_size}"),
        )?;
        let eye_split_limit = o.eye_split_limit.unwrap_or(d.eye_split_limit);
        self.check(
            eye_split_limit <= MAX_EYE_SPLIT_LIMIT,
            || at(loc, "eye_split_limit"),
            &format!("must be at most {MAX_EYE_SPLIT_LIMIT}, got {eye_split_limit}"),
        )?;
        let pixel_filter = match o.pixel_filter {
            None => d.pixel_filter,
            Some(f) => self.filter(f, &at(loc, "pixel_filter"))?,
        };
        let shading_interpolation = match o.shading_interpolation {
            None => d.shading_interpolation,
            Some(RawInterpolation::Smooth) => ShadingInterpolation::Smooth,
            Some(RawInterpolation::Constant) => ShadingInterpolation::Constant,
        };
        let background = o
            .background
            .map_or(d.background, |b| [b[0].0, b[1].0, b[2].0]);
        self.check(
            background.iter().all(|&c| c >= 0.0),
            || at(loc, "background"),
            "colour components must not be negative",
        )?;
        let light_samples = o.light_samples.unwrap_or(d.light_samples);
        self.check(
            (1..=MAX_LIGHT_SAMPLES).contains(&light_samples),
            || at(loc, "light_samples"),
            &format!("must be 1 to {MAX_LIGHT_SAMPLES}, got {light_samples}"),
        )?;
        let outputs = o
            .outputs
            .unwrap_or_default()
            .into_iter()
            .enumerate()
            .map(|(i, out)| self.output(out, &idx(&at(loc, "outputs"), i)))
            .collect::<Res<Vec<_>>>()?;
        Ok(Options {
            resolution,
            pixel_samples,
            shading_rate,
            bucket_size,
            max_grid_size,
            eye_split_limit,
            pixel_filter,
            shading_interpolation,
            background,
            seed: o.seed.unwrap_or(d.seed),
            light_samples,
            outputs,
        })
    }

    pub(super) fn filter(&self, f: RawFilter, loc: &str) -> Res<PixelFilter> {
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
            None => [default_filter_width(kind); 2],
        };
        self.check(
            width.iter().all(|&w| w > 0.0 && w <= MAX_FILTER_WIDTH),
            || at(loc, "width"),
            &format!("must be positive and at most {MAX_FILTER_WIDTH} pixels, got {width:?}"),
        )?;
        Ok(PixelFilter { kind, width })
    }

    pub(super) fn output(&self, o: RawOutput, loc: &str) -> Res<Output> {
        if o.path.is_empty() {
            return Err(self.err(at(loc, "path"), "an output path must not be empty"));
        }
        let path = self.dir.join(&o.path);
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
        Ok(Output {
            path,
            aovs: o.aovs,
            half_float: o.half_float,
        })
    }
}
