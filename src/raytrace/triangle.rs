//! Ray-triangle intersection: the watertight test of Woop, Benthin and Wald (JCGT 2013).
//!
//! The ray is sheared so that it runs along +z from the origin; the triangle's edge functions
//! are then evaluated in 2D, with a double-precision fallback when one is exactly zero. A ray
//! through a shared edge or vertex hits at least one of the triangles meeting there, so rays
//! cannot slip through the seams of a tessellated surface.

use glam::Vec3;

/// A ray prepared for the watertight test (and for slab tests against boxes).
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Direction (need not be unit length; distances are in its units).
    pub dir: Vec3,
    /// Component-wise reciprocal of `dir`, for box tests.
    pub inv_dir: Vec3,
    /// Index of the axis along which `dir` is largest, then the other two, wound so the
    /// shear keeps the triangles' orientation.
    k: [usize; 3],
    /// Shear constants.
    shear: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir` (non-zero).
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Ray {
            origin,
            dir,
            inv_dir: dir.recip(),
            k: [kx, ky, kz],
            shear: Vec3::new(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]),
        }
    }

    /// Distance along the ray to triangle (`a`, `b`, `c`) when it is hit strictly between
    /// `t_min` and `t_max`, either side facing.
    #[inline]
    pub fn hit_triangle(&self, a: Vec3, b: Vec3, c: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        self.hit_triangle_at(a, b, c, t_min, t_max).map(|(t, _)| t)
    }

    /// [`Ray::hit_triangle`] with where the hit is: its barycentric weights of `a`, `b` and
    /// `c` (summing to 1).
    #[inline]
    pub fn hit_triangle_at(
        &self,
        a: Vec3,
        b: Vec3,
        c: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, Vec3)> {
        let [kx, ky, kz] = self.k;
        let (sx, sy, sz) = (self.shear.x, self.shear.y, self.shear.z);
        let a = (a - self.origin).to_array();
        let b = (b - self.origin).to_array();
        let c = (c - self.origin).to_array();
        let ax = a[kx] - sx * a[kz];
        let ay = a[ky] - sy * a[kz];
        let bx = b[kx] - sx * b[kz];
        let by = b[ky] - sy * b[kz];
        let cx = c[kx] - sx * c[kz];
        let cy = c[ky] - sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let d =
                |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
            u = d(cx, by, cy, bx);
            v = d(ax, cy, ay, cx);
            w = d(bx, ay, by, ax);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = (u * (sz * a[kz]) + v * (sz * b[kz]) + w * (sz * c[kz])) / det;
        (t > t_min && t < t_max).then(|| (t, Vec3::new(u, v, w) / det))
    }

    /// Whether the ray meets box [`min`, `max`] between `t_min` and `t_max`.
    #[inline]
    pub fn hits_box(&self, min: Vec3, max: Vec3, t_min: f32, t_max: f32) -> bool {
        let t0 = (min - self.origin) * self.inv_dir;
        let t1 = (max - self.origin) * self.inv_dir;
        // NaN (0 × ∞ on a box face) is dropped by min/max, so such rays are kept, not lost.
        let near = t0.min(t1).max_element().max(t_min);
        let far = t0.max(t1).min_element().min(t_max);
        near <= far * (1.0 + 2.0 * f32::EPSILON * 3.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_and_misses_outside() {
        let (a, b, c) = (
            Vec3::new(-1.0, -1.0, 2.0),
            Vec3::new(1.0, -1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
        );
        let r = Ray::new(Vec3::ZERO, Vec3::Z);
        assert!((r.hit_triangle(a, b, c, 0.0, 10.0).unwrap() - 2.0).abs() < 1e-6);
        // Either winding.
        assert!(r.hit_triangle(a, c, b, 0.0, 10.0).is_some());
        assert!(r.hit_triangle(a, b, c, 0.0, 1.5).is_none(), "beyond t_max");
        let off = Ray::new(Vec3::new(2.0, 0.0, 0.0), Vec3::Z);
        assert!(off.hit_triangle(a, b, c, 0.0, 10.0).is_none());
    }

    #[test]
    fn rays_through_a_shared_edge_never_slip_through() {
        // Two triangles sharing the diagonal of a quad; rays aimed exactly at the diagonal.
        let (p00, p10, p01, p11) = (
            Vec3::new(-1.0, -1.0, 3.0),
            Vec3::new(1.0, -1.0, 3.3),
            Vec3::new(-1.0, 1.0, 2.7),
            Vec3::new(1.0, 1.0, 3.0),
        );
        for i in 0..=200 {
            let s = -1.0 + 2.0 * i as f32 / 200.0;
            let target = p10.lerp(p01, (s + 1.0) / 2.0);
            let r = Ray::new(
                Vec3::new(0.01, -0.02, 0.0),
                target - Vec3::new(0.01, -0.02, 0.0),
            );
            let hit = r.hit_triangle(p00, p10, p01, 0.0, 2.0).is_some()
                || r.hit_triangle(p10, p11, p01, 0.0, 2.0).is_some();
            assert!(hit, "ray {i} slipped through the shared edge");
        }
    }
}
