//! Area lights sampled stochastically: spheres by the cone of directions they fill, rectangles
//! and disks uniformly by area. Radiances follow Cycles' conversion of Blender's watts: a
//! sphere of power P and radius r has radiance P / (4π² r²) (radiant intensity P / 4π, as the
//! point light it becomes when r → 0), an area light of power P and area A has P / (πA): a
//! Lambertian emitter of exactly that power, as Cycles renders Blender's area lights (measured
//! against Blender 5.0: a 1 × 1 m and a 3 × 2 m rectangle and a 1 m disk of 100 W light the
//! floor below them as P / (πA) predicts, within 0.2 %).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

/// One sample of a light seen from a point: unit direction to it, irradiance it delivers on a
/// surface facing it (divided by the sample's density, no cosine at the receiver) and the
/// distance to the sampled point.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction towards the light.
    pub l: Vec3,
    /// Irradiance estimate of this sample alone.
    pub e: Vec3,
    /// Distance to the point sampled on the light (infinite for lights at infinity).
    pub distance: f32,
}

/// A sphere of `radius` at `center` with uniform `radiance`, sampled over the cone it subtends
/// at `p` with `u` in [0, 1)².
pub fn sample_sphere(
    center: Vec3,
    radius: f32,
    radiance: Vec3,
    p: Vec3,
    u: Vec2,
) -> Option<LightSample> {
    let to = center - p;
    let d2 = to.length_squared();
    let r2 = radius * radius;
    if d2 <= r2 {
        return None; // inside the light: it lights nothing here
    }
    let d = d2.sqrt();
    let w = to / d;
    let sin2_max = r2 / d2;
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    // 1 − cos θmax without cancellation for small, far spheres.
    let one_minus_cos_max = sin2_max / (1.0 + cos_max);
    let one_minus_cos = u.x * one_minus_cos_max;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (t, b) = w.any_orthonormal_pair();
    let l = (t * (sin * phi.cos()) + b * (sin * phi.sin()) + w * cos).normalize();
    // Nearest intersection with the sphere along l.
    let along = d * cos;
    let distance = along - (r2 - d2 * sin * sin).max(0.0).sqrt();
    let solid_angle = 2.0 * PI * one_minus_cos_max;
    Some(LightSample {
        l,
        e: radiance * solid_angle,
        distance,
    })
}

/// A one-sided planar emitter: a parallelogram `center ± x ± y` (rectangle) or the ellipse
/// inscribed in it (disk), emitting along `normal`.
#[derive(Debug, Clone, Copy)]
pub struct Planar {
    /// Centre.
    pub center: Vec3,
    /// Half extent along the first side (the radius vector for a disk).
    pub x: Vec3,
    /// Half extent along the second side.
    pub y: Vec3,
    /// Unit normal on the emitting side.
    pub normal: Vec3,
    /// Area in m².
    pub area: f32,
    /// Whether the shape is the inscribed ellipse.
    pub disk: bool,
    /// Emitted radiance.
    pub radiance: Vec3,
}

impl Planar {
    /// Builds the emitter; the area follows from the extents.
    pub fn new(center: Vec3, x: Vec3, y: Vec3, normal: Vec3, disk: bool, power: Vec3) -> Planar {
        let parallelogram = 4.0 * x.cross(y).length();
        let area = if disk {
            parallelogram * PI / 4.0
        } else {
            parallelogram
        };
        Planar {
            center,
            x,
            y,
            normal,
            area,
            disk,
            radiance: if area > 0.0 {
                power / (PI * area)
            } else {
                Vec3::ZERO
            },
        }
    }

    /// Samples a point uniformly over the shape with `u` in [0, 1)².
    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let (a, b) = if self.disk {
            concentric_disk(u)
        } else {
            (2.0 * u.x - 1.0, 2.0 * u.y - 1.0)
        };
        let q = self.center + self.x * a + self.y * b;
        let to = q - p;
        let d2 = to.length_squared();
        if d2 <= 0.0 || self.area <= 0.0 {
            return None;
        }
        let d = d2.sqrt();
        let l = to / d;
        let cos_light = -l.dot(self.normal);
        if cos_light <= 0.0 {
            return None; // behind the emitting side
        }
        Some(LightSample {
            l,
            e: self.radiance * (cos_light * self.area / d2),
            distance: d,
        })
    }
}

/// Shirley and Chiu's concentric map from the square to the unit disk (keeps strata compact).
fn concentric_disk(u: Vec2) -> (f32, f32) {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, PI / 4.0 * (b / a))
    } else {
        (b, PI / 2.0 - PI / 4.0 * (a / b))
    };
    (r * phi.cos(), r * phi.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean irradiance estimate over a stratified set of `n`² samples, on a surface facing
    /// `facing` (cosine applied here).
    fn irradiance(sample: impl Fn(Vec2) -> Option<LightSample>, facing: Vec3, n: usize) -> f32 {
        let mut sum = 0.0;
        for j in 0..n {
            for i in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                if let Some(s) = sample(u) {
                    sum += s.e.x * s.l.dot(facing).max(0.0);
                }
            }
        }
        sum / (n * n) as f32
    }

    #[test]
    fn a_far_sphere_is_a_point_light_of_the_same_power() {
        // 100 W, radius 0.1 at 5 m: E = (100 / 4π) / 25.
        let power = 100.0;
        let r: f32 = 0.1;
        let radiance = Vec3::splat(power / (4.0 * PI * PI * r * r));
        let c = Vec3::new(0.0, 0.0, 5.0);
        let e = irradiance(
            |u| sample_sphere(c, r, radiance, Vec3::ZERO, u),
            Vec3::Z,
            16,
        );
        let expect = power / (4.0 * PI) / 25.0;
        assert!((e / expect - 1.0).abs() < 2e-3, "{e} vs {expect}");
    }

    #[test]
    fn a_square_light_matches_the_analytic_irradiance() {
        // A 2 × 2 m square at height h facing down onto the point below its centre. The form
        // factor from a point to a parallel a × b rectangle with a corner above it, at unit
        // height, is 1/(2π) [a/√(1+a²) atan(b/√(1+a²)) + b/√(1+b²) atan(a/√(1+b²))]; the
        // square is four such 1 × 1 quarters (a = b = 1/h) and E = π L F.
        let h: f32 = 1.5;
        let power = Vec3::splat(400.0);
        let light = Planar::new(
            Vec3::new(0.0, 0.0, h),
            Vec3::X,
            Vec3::Y,
            -Vec3::Z,
            false,
            power,
        );
        assert!((light.area - 4.0).abs() < 1e-6);
        assert!((light.radiance.x - 100.0 / PI).abs() < 1e-4, "P / πA");
        let e = irradiance(|u| light.sample(Vec3::ZERO, u), Vec3::Z, 64);
        let a = 1.0 / h;
        let s = (1.0 + a * a).sqrt();
        let quarter = (a / s) * (a / s).atan() / PI;
        let expect = PI * light.radiance.x * 4.0 * quarter;
        assert!((e / expect - 1.0).abs() < 5e-3, "{e} vs {expect}");
        // From behind, nothing.
        assert!(light
            .sample(Vec3::new(0.0, 0.0, 3.0), Vec2::splat(0.5))
            .is_none());
    }

    #[test]
    fn a_disk_light_matches_the_analytic_irradiance() {
        // Disk of radius R at height h on the axis: E = π L R² / (h² + R²).
        let (r, h) = (0.5f32, 2.0f32);
        let light = Planar::new(
            Vec3::new(0.0, 0.0, h),
            Vec3::X * r,
            Vec3::Y * r,
            -Vec3::Z,
            true,
            Vec3::ONE,
        );
        assert!((light.area - PI * r * r).abs() < 1e-5);
        let e = irradiance(|u| light.sample(Vec3::ZERO, u), Vec3::Z, 64);
        let expect = PI * light.radiance.x * r * r / (h * h + r * r);
        assert!((e / expect - 1.0).abs() < 5e-3, "{e} vs {expect}");
    }
}
