//! The shadow interface: what a light asks of whatever knows where the scene's surfaces are.
//!
//! Shading names only this trait; the ray tracer ([`crate::raytrace::Occluders`]) implements
//! it, so shading does not depend on how shadows are found and the tracer does not depend on
//! shading.

use glam::Vec3;

/// Answers shadow queries between shading points and lights, in camera space.
pub trait Visibility: Send + Sync + std::fmt::Debug {
    /// Where a shadow ray from shading point `p` with unit normal `n` (on the side the light
    /// is) starts: far enough off the surface that the ray does not hit the surface it leaves.
    fn shadow_origin(&self, p: Vec3, n: Vec3) -> Vec3;

    /// Fraction of light (per channel) that gets from `origin` to `origin + dir · t_max`: 0
    /// behind an opaque surface, the product of `1 − opacity` over the surfaces crossed.
    fn transmission(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Vec3;

    /// [`Visibility::transmission`] of each segment `(origin, dir, t_max)` of `rays`, into
    /// `out` (as long): the same answers, traced together where the tracer can.
    fn transmissions(&self, rays: &[(Vec3, Vec3, f32)], out: &mut [Vec3]) {
        debug_assert_eq!(rays.len(), out.len());
        for (o, &(origin, dir, t_max)) in out.iter_mut().zip(rays) {
            *o = self.transmission(origin, dir, t_max);
        }
    }
}
