//! Ray tracing for shadows: the scene as triangles in an Embree scene, and visibility queries
//! on it.
//!
//! Interface: [`Occluders::build`] tessellates the frame's [`Surfaces`] once per frame (before
//! the buckets run) and builds Embree's hierarchy over the triangles; buckets share it
//! read-only, querying it from any thread. It answers shading's [`Visibility`] queries:
//! `transmission` (and `transmissions`, for many segments traced in Embree's packets) says how
//! much light gets through along a segment, the product of
//! `1 − opacity` over the surfaces it crosses (where an object's opacity varies over its
//! surface, from its shader at the hit's texture coordinates and vertex alpha: texture alpha,
//! vertex alpha and cut-outs cut shadows as they cut the image; [`Occluders::transmission_at`] is the one place a hit's
//! opacity is looked up), and `shadow_origin` moves a shading point off its surface by the
//! bias that avoids both self-shadowing ("acne") and light leaking past contact points.
//! Displacement comes in as a function from the caller, so the tracer does not call shading.
//! [`take_shadow_rays`] hands the calling thread's ray count to the statistics.

mod shadow_scene;
mod stitch;
mod tessellate;

use std::cell::Cell;
use std::time::{Duration, Instant};

use std::sync::Arc;

use glam::Vec3;

use crate::camera::Camera;
use crate::grid::Grid;
use crate::primitives::Primitive;
use crate::shading::{SurfaceShader, Visibility};

use shadow_scene::PACKET;
pub use shadow_scene::{EmbreeError, Mesh, ShadowScene};
use tessellate::VARYING;
pub use tessellate::{
    footprint, triangles as shadow_triangles, Tessellation, Varies, VaryingTriangle, TOLERANCE_PX,
};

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
    /// Per object, its surface shader: where its [`SurfaceShader::shadow_opacity`] varies,
    /// shadow rays ask it at their hits instead of using `transmission`.
    pub shaders: Vec<Arc<dyn SurfaceShader>>,
    /// The camera, whose pixel size at each depth sets the tessellation tolerance.
    pub camera: &'a Camera,
    /// Moves a diced grid as its object's displacement does the camera's grids.
    pub displace: &'a (dyn Fn(&mut Grid) + Sync),
}

/// The scene's surfaces as seen by shadow rays.
#[derive(Debug)]
pub struct Occluders {
    scene: ShadowScene,
    /// Per see-through triangle (Embree's index of it), its tessellation tag.
    see_through_tags: Vec<u32>,
    /// Per object, the fraction of light its surfaces let through (1 − opacity).
    transmission: Vec<Vec3>,
    /// Per triangle whose opacity varies: its object, its corners' st and vertex alpha.
    varying: Vec<VaryingTriangle>,
    /// Per object, its shader when its opacity varies over the surface.
    shaders: Vec<Option<Arc<dyn SurfaceShader>>>,
    /// Triangles in the scene.
    triangles: usize,
    /// Bias in pixels at the shading point's depth.
    bias_px: f32,
    camera: Camera,
    /// Time the tessellation and build took.
    pub build_time: Duration,
}

impl Occluders {
    /// Tessellates `surfaces` and builds the hierarchy over their triangles on `threads`
    /// threads. An object's shader is asked at the hits where its opacity varies: over st
    /// where it answers at alpha 1, with the vertex alpha where it answers at alpha 0 (see
    /// [`SurfaceShader::shadow_opacity`]).
    pub fn build(surfaces: &Surfaces, threads: usize) -> Result<Occluders, EmbreeError> {
        let t = Instant::now();
        let varies: Vec<Varies> = (0..surfaces.transmission.len())
            .map(|o| {
                let answers = |alpha| {
                    surfaces
                        .shaders
                        .get(o)
                        .is_some_and(|s| s.shadow_opacity(glam::Vec2::ZERO, alpha).is_some())
                };
                Varies {
                    st: answers(1.0),
                    alpha: answers(0.0),
                }
            })
            .collect();
        let shaders: Vec<Option<Arc<dyn SurfaceShader>>> = varies
            .iter()
            .zip(0..)
            .map(|(v, o)| (v.st || v.alpha).then(|| surfaces.shaders[o].clone()))
            .collect();
        let mesh = tessellate::triangles(surfaces, &varies, threads);
        let triangles = mesh.len();
        let transmission: Vec<Vec3> = surfaces
            .transmission
            .iter()
            .map(|t| t.clamp(Vec3::ZERO, Vec3::ONE))
            .collect();
        // Opaque triangles end a ray at their first hit, inside Embree; the others call back.
        let scene = ShadowScene::build(mesh.opaque, mesh.see_through, threads)?;
        Ok(Occluders {
            scene,
            see_through_tags: mesh.see_through_tags,
            triangles,
            varying: mesh.varying,
            shaders,
            transmission,
            bias_px: (mesh.error_px.max(TOLERANCE_PX) + BIAS_MARGIN_PX).min(MAX_BIAS_PX),
            camera: surfaces.camera.clone(),
            build_time: t.elapsed(),
        })
    }

    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.triangles
    }

    /// Bytes held by the hierarchy, its triangles and their opacity data.
    pub fn bytes(&self) -> usize {
        self.scene.bytes()
            + self.see_through_tags.len() * std::mem::size_of::<u32>()
            + self.varying.len() * std::mem::size_of::<VaryingTriangle>()
    }
}

impl Occluders {
    /// The fraction of light a triangle with `tag` lets through at barycentric `bary`: its
    /// object's constant transmission, or, where its opacity varies, 1 − its shader's opacity
    /// at the texture coordinates and vertex alpha there. Every see-through hit's opacity
    /// comes from here.
    #[inline]
    pub fn transmission_at(&self, tag: u32, bary: Vec3) -> Vec3 {
        if tag & VARYING == 0 {
            return self.transmission[tag as usize];
        }
        let VaryingTriangle { object, st, alpha } = self.varying[(tag & !VARYING) as usize];
        let at = st[0] * bary.x + st[1] * bary.y + st[2] * bary.z;
        let alpha = Vec3::from_array(alpha).dot(bary);
        let shader = self.shaders[object as usize].as_ref();
        match shader.and_then(|s| s.shadow_opacity(at, alpha)) {
            Some(opacity) => (Vec3::ONE - opacity).clamp(Vec3::ZERO, Vec3::ONE),
            None => self.transmission[object as usize],
        }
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
        let mut through = Vec3::ONE;
        let blocked = self.scene.occluded(origin, dir, t_max, &mut |_, i, bary| {
            through *= self.transmission_at(self.see_through_tags[i as usize], bary);
            through.max_element() > OPAQUE
        });
        let_through(blocked, through)
    }

    /// The segments traced [`PACKET`] at a time, as Embree's packets: a grid's rays towards
    /// one light start close together and head nearly the same way, so they share most of
    /// their traversal.
    fn transmissions(&self, rays: &[(Vec3, Vec3, f32)], out: &mut [Vec3]) {
        debug_assert_eq!(rays.len(), out.len());
        for (rays, out) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)) {
            SHADOW_RAYS.with(|c| c.set(c.get() + rays.len() as u64));
            let mut through = [Vec3::ONE; PACKET];
            let blocked = self.scene.occluded_packet(rays, &mut |lane, i, bary| {
                let t = &mut through[lane];
                *t *= self.transmission_at(self.see_through_tags[i as usize], bary);
                t.max_element() > OPAQUE
            });
            for (k, o) in out.iter_mut().enumerate() {
                *o = let_through(blocked[k], through[k]);
            }
        }
    }
}

/// What a shadow ray lets through: nothing when it was blocked or what it crossed let almost
/// nothing through, else the product of the crossed surfaces' transmissions.
fn let_through(blocked: bool, through: Vec3) -> Vec3 {
    if blocked || through.max_element() <= OPAQUE {
        Vec3::ZERO
    } else {
        through
    }
}
