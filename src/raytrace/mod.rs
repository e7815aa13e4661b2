//! Ray tracing for shadows: the scene as triangles in a BVH, and visibility queries on it.
//!
//! Interface: [`Occluders::build`] tessellates the frame's [`Surfaces`] once per frame (before
//! the buckets run) and builds the hierarchy; buckets share it read-only. It answers shading's
//! [`Visibility`] queries: `transmission` says how much light gets through along a segment, the
//! product of `1 − opacity` over the surfaces it crosses, and `shadow_origin` moves a shading
//! point off its surface by the bias that avoids both self-shadowing ("acne") and light leaking
//! past contact points. Displacement comes in as a function from the caller, so the tracer does
//! not call shading. [`take_shadow_rays`] hands the calling thread's ray count to the
//! statistics.

mod bvh;
mod tessellate;
mod triangle;

use std::cell::Cell;
use std::time::{Duration, Instant};

use glam::Vec3;

use crate::camera::Camera;
use crate::grid::Grid;
use crate::primitives::Primitive;
use crate::shading::Visibility;

pub use bvh::Bvh;
pub use tessellate::{footprint, TOLERANCE_PX};
pub use triangle::Ray;

thread_local! {
    static SHADOW_RAYS: Cell<u64> = const { Cell::new(0) };
}

/// Shadow rays this thread traced since the last call (counted without sharing a cache line).
pub fn take_shadow_rays() -> u64 {
    SHADOW_RAYS.with(|c| c.replace(0))
}

/// Below this transmission a shadow ray counts as fully blocked.
const OPAQUE: f32 = 1e-4;
/// Bias in pixels at the point's depth, on top of the tessellation error: the shading grid's
/// own distance from the surface (a fraction of a micropolygon) and rounding.
const BIAS_MARGIN_PX: f32 = 0.25;
/// Most bias, in pixels, whatever the tessellation error (a far, coarse patch must not push
/// every shadow off its surface).
const MAX_BIAS_PX: f32 = 4.0;

/// What the shadow rays' scene is made from.
pub struct Surfaces<'a> {
    /// The frame's top-level primitives, in camera space.
    pub primitives: &'a [Primitive],
    /// Per object, the fraction of light its surfaces let through (1 − opacity, per channel).
    pub transmission: Vec<Vec3>,
    /// The camera, whose pixel size at each depth sets the tessellation tolerance.
    pub camera: &'a Camera,
    /// Moves a diced grid as its object's displacement does the camera's grids.
    pub displace: &'a (dyn Fn(&mut Grid) + Sync),
}

/// The scene's surfaces as seen by shadow rays.
#[derive(Debug)]
pub struct Occluders {
    bvh: Bvh,
    /// Per object, the fraction of light its surfaces let through (1 − opacity).
    transmission: Vec<Vec3>,
    /// Whether any object lets light through (else the first hit ends a ray).
    any_transparent: bool,
    /// Bias in pixels at the shading point's depth.
    bias_px: f32,
    camera: Camera,
    /// Time the tessellation and build took.
    pub build_time: Duration,
}

impl Occluders {
    /// Tessellates `surfaces` and builds the hierarchy over their triangles.
    pub fn build(surfaces: &Surfaces) -> Occluders {
        let t = Instant::now();
        let (triangles, tags, error_px) = tessellate::triangles(surfaces);
        let transmission: Vec<Vec3> = surfaces
            .transmission
            .iter()
            .map(|t| t.clamp(Vec3::ZERO, Vec3::ONE))
            .collect();
        Occluders {
            bvh: Bvh::build(triangles, tags),
            any_transparent: transmission.iter().any(|t| t.max_element() > OPAQUE),
            transmission,
            bias_px: (error_px.max(TOLERANCE_PX) + BIAS_MARGIN_PX).min(MAX_BIAS_PX),
            camera: surfaces.camera.clone(),
            build_time: t.elapsed(),
        }
    }

    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.bvh.len()
    }

    /// Bytes held by the hierarchy.
    pub fn bytes(&self) -> usize {
        self.bvh.bytes()
    }
}

impl Visibility for Occluders {
    /// Where a shadow ray from shading point `p` with unit normal `n` (on the side the light
    /// is) starts: off the surface by the tessellation error plus a margin, scaled to `p`'s
    /// depth, so the ray clears the triangles of its own surface without skipping a nearby one.
    #[inline]
    fn shadow_origin(&self, p: Vec3, n: Vec3) -> Vec3 {
        let bias =
            self.bias_px * footprint(&self.camera, p.length()) + 1e-5 * p.abs().max_element();
        p + n * bias
    }

    /// Fraction of light (per channel) that gets from `origin` to `origin + dir · t_max`: 0
    /// behind an opaque surface, the product of `1 − opacity` over the surfaces crossed.
    fn transmission(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Vec3 {
        SHADOW_RAYS.with(|c| c.set(c.get() + 1));
        let ray = Ray::new(origin, dir);
        let mut through = Vec3::ONE;
        self.bvh.for_each_hit(&ray, 0.0, t_max, |object| {
            if self.any_transparent {
                through *= self.transmission[object as usize];
            } else {
                through = Vec3::ZERO;
            }
            through.max_element() > OPAQUE
        });
        if through.max_element() > OPAQUE {
            through
        } else {
            Vec3::ZERO
        }
    }
}
