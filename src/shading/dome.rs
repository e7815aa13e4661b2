//! The dome (environment) light: radiance from every direction, constant or from a lat-long
//! image, lighting a point by cosine-weighted hemisphere sampling so that, with ray-traced
//! visibility, it gives ambient occlusion.
//!
//! The image is mapped as Cycles maps an equirectangular world texture, carried from Blender's
//! Z-up frame to the scene format's Y-up one as the glTF exporter turns it: u = ½ + atan2(z, x)
//! / 2π and v = ½ − asin(y) / π (v = 0 on the top row), so the image centre looks along +X and
//! the top row straight up.

use std::f32::consts::PI;
use std::path::Path;

use glam::{Mat3, Vec2, Vec3};
use reyes_scene::ImageSource;

use crate::texture::{decode_texels, srgb_to_linear, Texels};

/// Most texels a dome image keeps (8192 × 4096, 384 MiB of radiance): a larger one is reduced
/// to fit while it is decoded (halving it each way as often as needed). Lighting from a dome
/// needs far fewer; a background seen through a wide lens at 4K about this many.
pub const MAX_TEXELS: u64 = 1 << 25;

/// A lat-long image of linear radiance.
#[derive(Debug)]
pub struct LatLong {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

impl LatLong {
    /// Reads an EXR or Radiance HDR file (linear), or a PNG (decoded from sRGB), through the
    /// textures' decoder: the file read within its bounds and reduced while decoding to at
    /// most [`MAX_TEXELS`].
    pub fn read(path: &Path) -> Result<LatLong, String> {
        let name = path.display();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if !matches!(ext.as_deref(), Some("exr" | "hdr" | "png")) {
            return Err(format!(
                "dome texture `{name}`: the extension must be .exr, .hdr or .png"
            ));
        }
        let decoded = decode_texels(&ImageSource::File(path.to_path_buf()), MAX_TEXELS)
            .map_err(|e| format!("dome texture `{name}`: {e}"))?
            .image;
        let (width, height) = (decoded.width, decoded.height);
        let texels: Vec<Vec3> = match decoded.texels {
            Texels::Floats(t) => t.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            Texels::Bytes(t) => t
                .iter()
                .map(|p| {
                    Vec3::new(
                        srgb_byte_to_linear(p[0]),
                        srgb_byte_to_linear(p[1]),
                        srgb_byte_to_linear(p[2]),
                    )
                })
                .collect(),
        };
        if width == 0 || height == 0 {
            return Err(format!("dome texture `{name}` has no pixels"));
        }
        if texels
            .iter()
            .any(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            return Err(format!(
                "dome texture `{name}` holds negative or non-finite values"
            ));
        }
        Ok(LatLong {
            width,
            height,
            texels,
        })
    }

    /// A uniform image (for tests and constant domes given as images).
    pub fn uniform(value: Vec3) -> LatLong {
        LatLong {
            width: 1,
            height: 1,
            texels: vec![value],
        }
    }

    /// Bilinearly filtered radiance towards unit world direction `d`.
    pub fn lookup(&self, d: Vec3) -> Vec3 {
        let u = 0.5 + d.z.atan2(d.x) / (2.0 * PI);
        let v = 0.5 - d.y.clamp(-1.0, 1.0).asin() / PI;
        let x = u * self.width as f32 - 0.5;
        let y = (v * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let col = |i: f32| (i as isize).rem_euclid(self.width as isize) as usize;
        let row = |j: f32| (j as usize).min(self.height - 1);
        let t = |i: f32, j: f32| self.texels[row(j) * self.width + col(i)];
        let top = t(x0, y0).lerp(t(x0 + 1.0, y0), fx);
        let bottom = t(x0, y0 + 1.0).lerp(t(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }
}

/// The dome as the shading code sees it, in camera space.
#[derive(Debug, Clone)]
pub struct Dome {
    /// Radiance (colour × strength), times the image when there is one.
    pub radiance: Vec3,
    /// The image, if any.
    pub map: Option<std::sync::Arc<LatLong>>,
    /// Camera space to the dome's own frame (world, undone by the dome's rotation).
    pub camera_to_dome: Mat3,
}

impl Dome {
    /// Radiance arriving from camera-space unit direction `l`.
    #[inline]
    pub fn radiance_from(&self, l: Vec3) -> Vec3 {
        match &self.map {
            None => self.radiance,
            Some(m) => self.radiance * m.lookup((self.camera_to_dome * l).normalize_or_zero()),
        }
    }

    /// A cosine-weighted direction about unit normal `n` for `u` in [0, 1)², with the
    /// irradiance estimate it stands for before the receiver's cosine: L · π / cos θ (so that
    /// the shading's E · cos θ is the estimator L · π of the cosine-weighted integral).
    #[inline]
    pub fn sample(&self, n: Vec3, u: Vec2) -> Option<(Vec3, Vec3)> {
        let r = u.x.sqrt();
        let phi = 2.0 * PI * u.y;
        let cos = (1.0 - u.x).max(0.0).sqrt();
        if cos <= 1e-6 {
            return None;
        }
        let (t, b) = n.any_orthonormal_pair();
        let l = (t * (r * phi.cos()) + b * (r * phi.sin()) + n * cos).normalize();
        Some((l, self.radiance_from(l) * (PI / cos)))
    }
}

/// An 8-bit sRGB-encoded value as linear radiance.
fn srgb_byte_to_linear(c: u8) -> f32 {
    srgb_to_linear(f32::from(c) / 255.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lat_long_mapping_puts_up_at_the_top_and_plus_x_at_the_centre() {
        // 4 × 2 image: top row bright, bottom dark; columns tagged in green.
        let mut texels = Vec::new();
        for row in 0..2 {
            for col in 0..4 {
                texels.push(Vec3::new(if row == 0 { 1.0 } else { 0.0 }, col as f32, 0.0));
            }
        }
        let m = LatLong {
            width: 4,
            height: 2,
            texels,
        };
        assert!(m.lookup(Vec3::Y).x > 0.99);
        assert!(m.lookup(-Vec3::Y).x < 0.01);
        // +X is u = 0.5: between columns 1 and 2.
        assert!((m.lookup(Vec3::X).y - 1.5).abs() < 1e-4);
    }

    #[test]
    fn cosine_sampling_of_a_uniform_dome_gives_pi_l() {
        let dome = Dome {
            radiance: Vec3::splat(2.0),
            map: None,
            camera_to_dome: Mat3::IDENTITY,
        };
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let (l, e) = dome.sample(n, Vec2::new(0.3, 0.7)).unwrap();
        assert!((l.length() - 1.0).abs() < 1e-5 && l.dot(n) > 0.0);
        // E · cos θ = L π whatever the direction.
        assert!((e.x * l.dot(n) - 2.0 * PI).abs() < 1e-3);
    }
}
