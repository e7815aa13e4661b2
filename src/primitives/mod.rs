//! Primitives: the closed set of surfaces the renderer splits and dices.
//!
//! Interface (after Aqsis 2's newcore and pbrt's shapes): every [`Primitive`] gives its
//! camera-space [`Primitive::bound`] (over all motion keys, grown by the displacement bound),
//! its control hull for raster bounds and size estimates, [`Primitive::split`] into two halves
//! and [`Primitive::dice`] into a [`Grid`]. Whether to split or dice is decided elsewhere
//! ([`crate::dicing::decide`]), from data every motion key shares, so all keys split alike.
//! Each side of a primitive refers to a shared [`edge::EdgeRef`], which is what keeps
//! neighbouring grids free of cracks.
//!
//! Geometry is held in camera space (x right, y down, z forward), one control net per motion key.

pub mod assemble;
pub mod basis;
pub mod bicubic;
pub mod bilinear;
pub mod edge;

use glam::{Vec2, Vec3, Vec4};

use crate::camera::Camera;
use crate::grid::Grid;
use crate::math::Bound3;

pub use bicubic::BicubicPatch;
pub use bilinear::BilinearPatch;

/// The shading rate as dicing uses it: the longest micropolygon edge, in pixels, that the
/// options' shading rate (RenderMan's `ShadingRate`, an area in pixels) asks for. It is made
/// once per frame ([`crate::scene::Scene`] holds it) and is the only way the shading rate
/// reaches shared edges, splits and the dice decision, so they cannot disagree. It carries the
/// motion factor too, so a blurred surface's edges and interior are coarsened alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiceRate {
    edge_px: f32,
    motion_factor: f32,
}

/// Pixels of blur that, at motion factor 1, double the shading rate (RenderMan's scale).
const BLUR_DOUBLING_PX: f32 = 16.0;

impl DiceRate {
    /// The rate for a shading rate of `shading_rate` square pixels, with no motion factor.
    pub fn new(shading_rate: f32) -> DiceRate {
        DiceRate {
            edge_px: shading_rate.sqrt(),
            motion_factor: 0.0,
        }
    }

    /// The same rate, coarsened for blurred surfaces by `motion_factor` (RenderMan's
    /// `motionfactor`; see [`DiceRate::blurred`]).
    pub fn with_motion_factor(self, motion_factor: f32) -> DiceRate {
        DiceRate {
            motion_factor,
            ..self
        }
    }

    /// The rate for a surface that blurs `blur_px` pixels over the shutter or through the lens
    /// ([`Camera::blur_px`]): the shading rate times `1 + motion_factor · blur / 16`. Detail
    /// finer than the blur is smeared away, so shading and sampling it is wasted work.
    pub fn blurred(self, blur_px: f32) -> DiceRate {
        let scale = 1.0 + self.motion_factor * blur_px.max(0.0) / BLUR_DOUBLING_PX;
        if !(scale > 1.0 && scale.is_finite()) {
            return self;
        }
        DiceRate {
            edge_px: self.edge_px * scale.sqrt(),
            ..self
        }
    }

    /// Segments that cut a raster length of `length_px` into pieces no longer than the rate
    /// asks: the fewest whole number (not rounded up to a power of two, which would dice up to
    /// twice as finely as asked along each direction), at least 1 and at most `max`.
    pub fn segments(&self, length_px: f32, max: u32) -> u32 {
        let x = length_px / self.edge_px;
        if x.is_nan() || x <= 1.0 {
            return 1;
        }
        if x >= max as f32 {
            return max;
        }
        x.ceil() as u32
    }
}

/// Which parametric direction a split halves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitDirection {
    /// Cut at u = ½ of the primitive's range.
    U,
    /// Cut at v = ½ of the primitive's range.
    V,
}

/// What every primitive carries besides its geometry.
#[derive(Debug, Clone)]
pub struct Attributes {
    /// Index of the scene object it came from (material, name).
    pub object: u32,
    /// Range of the original surface's parameters it covers: `[u0, u1, v0, v1]`.
    pub uv: [f32; 4],
    /// Texture coordinates at the corners (0,0), (1,0), (0,1), (1,1), interpolated bilinearly.
    pub st: [Vec2; 4],
    /// A second set of texture coordinates at the corners (glTF's `TEXCOORD_1`), if any.
    pub st1: Option<[Vec2; 4]>,
    /// Vertex colours (linear RGB and alpha) at the corners, if any.
    pub color: Option<[Vec4; 4]>,
    /// How many times it has been split for crossing the eye plane.
    pub eye_splits: u8,
    /// How many times it has been split in all (a primitive past
    /// [`crate::dicing::MAX_SPLIT_DEPTH`] is culled, so no input can split forever).
    pub splits: u8,
    /// Whether dPdu × dPdv points inwards (the object transform mirrors space).
    pub flip_normals: bool,
    /// How far displacement may move the surface, in camera-space units.
    pub displacement_bound: f32,
    /// Whether it is a polygon mesh's triangle (a bilinear patch collapsed at its corners
    /// (0,1) = (1,1), its base v = 0 one side) or a piece split from one: planar, its rows
    /// parallel to the base, its sides straight.
    pub triangle: bool,
}

impl Attributes {
    /// Attributes of a whole input patch with corner texture coordinates `st`.
    pub fn new(object: u32, uv: [f32; 4], st: [Vec2; 4], flip_normals: bool) -> Attributes {
        Attributes {
            object,
            uv,
            st,
            st1: None,
            color: None,
            eye_splits: 0,
            splits: 0,
            flip_normals,
            displacement_bound: 0.0,
            triangle: false,
        }
    }

    /// The attributes of the two halves of a split in `dir`.
    pub fn split(&self, dir: SplitDirection, eye_split: bool) -> [Attributes; 2] {
        let [u0, u1, v0, v1] = self.uv;
        let eye_splits = self.eye_splits + u8::from(eye_split);
        let mut a = self.clone();
        let mut b = self.clone();
        a.eye_splits = eye_splits;
        b.eye_splits = eye_splits;
        a.splits = self.splits.saturating_add(1);
        b.splits = a.splits;
        match dir {
            SplitDirection::U => {
                let um = 0.5 * (u0 + u1);
                a.uv = [u0, um, v0, v1];
                b.uv = [um, u1, v0, v1];
            }
            SplitDirection::V => {
                let vm = 0.5 * (v0 + v1);
                a.uv = [u0, u1, v0, vm];
                b.uv = [u0, u1, vm, v1];
            }
        }
        [a.st, b.st] = split_corners(self.st, dir);
        if let Some(st1) = self.st1 {
            let [x, y] = split_corners(st1, dir);
            (a.st1, b.st1) = (Some(x), Some(y));
        }
        if let Some(color) = self.color {
            let [x, y] = split_corners(color, dir);
            (a.color, b.color) = (Some(x), Some(y));
        }
        [a, b]
    }
}

/// Values at the corners (0,0), (1,0), (0,1), (1,1) of the two halves of a split in `dir`,
/// interpolated bilinearly.
fn split_corners<T>(c: [T; 4], dir: SplitDirection) -> [[T; 4]; 2]
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
{
    let [c00, c10, c01, c11] = c;
    let mid = |a: T, b: T| (a + b) * 0.5;
    match dir {
        SplitDirection::U => {
            let (m0, m1) = (mid(c00, c10), mid(c01, c11));
            [[c00, m0, c01, m1], [m0, c10, m1, c11]]
        }
        SplitDirection::V => {
            let (m0, m1) = (mid(c00, c01), mid(c10, c11));
            [[c00, c10, m0, m1], [m0, m1, c01, c11]]
        }
    }
}

/// The closed set of surface types.
#[derive(Debug, Clone)]
pub enum Primitive {
    /// A bicubic Bezier patch (every cubic basis is converted to Bezier on input).
    Bicubic(BicubicPatch),
    /// A bilinear patch (also what polygons become).
    Bilinear(BilinearPatch),
}

impl Primitive {
    /// Attributes shared by every type.
    pub fn attributes(&self) -> &Attributes {
        match self {
            Primitive::Bicubic(p) => &p.attr,
            Primitive::Bilinear(p) => &p.attr,
        }
    }

    /// Attributes shared by every type, to change (the displacement bound).
    pub fn attributes_mut(&mut self) -> &mut Attributes {
        match self {
            Primitive::Bicubic(p) => &mut p.attr,
            Primitive::Bilinear(p) => &mut p.attr,
        }
    }

    /// Control points of every motion key: the surface lies in their convex hull.
    pub fn hull(&self) -> &[Vec3] {
        match self {
            Primitive::Bicubic(p) => p.keys.as_flattened(),
            Primitive::Bilinear(p) => p.keys.as_flattened(),
        }
    }

    /// Camera-space bound over all motion keys, grown by the displacement bound.
    pub fn bound(&self) -> Bound3 {
        Bound3::from_points(self.hull()).expanded(self.attributes().displacement_bound)
    }

    /// Raster bound of everything the primitive may cover (its hull, or its bound's corners when
    /// displacement may move it, at every motion key, grown by the circle of confusion through
    /// the lens), or `None` when part of it is on or behind the eye plane.
    pub fn raster_bound(&self, camera: &Camera) -> Option<crate::math::Rect> {
        let raster = if self.attributes().displacement_bound > 0.0 {
            camera.raster_bound(&self.bound().corners())
        } else {
            camera.raster_bound(self.hull())
        }?;
        if camera.lens.is_none() {
            return Some(raster);
        }
        let b = self.bound();
        let coc = camera
            .coc_radius_px(b.min.z)
            .max(camera.coc_radius_px(b.max.z));
        Some(raster.expanded(coc))
    }

    /// How far the primitive blurs, in pixels ([`Camera::blur_px`] of its control points).
    pub fn blur_px(&self, camera: &Camera) -> f32 {
        match self {
            Primitive::Bicubic(p) => camera.blur_px(&p.keys, 16),
            Primitive::Bilinear(p) => camera.blur_px(&p.keys, 4),
        }
    }

    /// Longest raster length of the control net's rows (along u) and columns (along v), over
    /// all motion keys: what the dice rates are estimated from.
    pub fn net_lengths(&self, camera: &Camera) -> (f32, f32) {
        match self {
            Primitive::Bicubic(p) => p.net_lengths(camera),
            Primitive::Bilinear(p) => p.net_lengths(camera),
        }
    }

    /// How much depth (camera z) changes along u and along v over the control net of the first
    /// motion key: the larger says which way an eye split should cut.
    pub fn depth_variation(&self) -> (f32, f32) {
        let (points, n): (&[Vec3], usize) = match self {
            Primitive::Bicubic(p) => (&p.keys[0], 4),
            Primitive::Bilinear(p) => (&p.keys[0], 2),
        };
        let z = |i: usize, j: usize| points[j * n + i].z;
        let range = |f: &dyn Fn(usize) -> f32| {
            let (lo, hi) = (0..n).fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), k| {
                (lo.min(f(k)), hi.max(f(k)))
            });
            hi - lo
        };
        let mut du = 0.0f32;
        let mut dv = 0.0f32;
        for k in 0..n {
            du = du.max(range(&|i| z(i, k)));
            dv = dv.max(range(&|j| z(k, j)));
        }
        (du, dv)
    }

    /// Whether it is a whole triangle, not a trapezoid split from one: a polygon mesh's
    /// triangle (a bilinear patch whose last two corners coincide at every motion key) or the
    /// part of one towards its apex.
    pub fn is_triangle(&self) -> bool {
        match self {
            Primitive::Bicubic(_) => false,
            Primitive::Bilinear(p) => p.attr.triangle && p.keys.iter().all(|c| c[2] == c[3]),
        }
    }

    /// The shared edges of the four sides: v = 0, u = 1, v = 1, u = 0.
    pub fn edges(&self) -> &[edge::EdgeRef; 4] {
        match self {
            Primitive::Bicubic(p) => &p.edges,
            Primitive::Bilinear(p) => &p.edges,
        }
    }

    /// The two halves of a split at the middle of `dir`; `eye_split` counts it against the eye
    /// split limit. The new edge between the halves gets its segment count from `camera`.
    pub fn split(
        &self,
        dir: SplitDirection,
        eye_split: bool,
        camera: &Camera,
        rate: DiceRate,
    ) -> [Primitive; 2] {
        match self {
            Primitive::Bicubic(p) => p
                .split(dir, eye_split, camera, rate)
                .map(Primitive::Bicubic),
            Primitive::Bilinear(p) => p
                .split(dir, eye_split, camera, rate)
                .map(Primitive::Bilinear),
        }
    }

    /// A grid of `nu` × `nv` micropolygons over the primitive, with boundary vertices on the
    /// shared edges.
    pub fn dice(&self, nu: usize, nv: usize) -> Grid {
        match self {
            Primitive::Bicubic(p) => p.dice(nu, nv),
            Primitive::Bilinear(p) => p.dice(nu, nv),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_coarsens_the_dice_rate_by_the_motion_factor() {
        let rate = DiceRate::new(1.0);
        assert_eq!(rate.blurred(64.0), rate, "no motion factor");
        let blurred = rate.with_motion_factor(1.0);
        assert_eq!(blurred.blurred(0.0), blurred);
        // 48 px of blur at factor 1: 4 times the shading rate, edges twice as long.
        assert_eq!(blurred.blurred(48.0).segments(16.0, 1 << 16), 8);
        assert_eq!(rate.segments(16.0, 1 << 16), 16);
        // Whole numbers of segments, not powers of two, within 1 and the limit.
        assert_eq!(rate.segments(9.2, 1 << 16), 10);
        assert_eq!(rate.segments(0.3, 1 << 16), 1);
        assert_eq!(rate.segments(1e30, 4096), 4096);
        assert_eq!(rate.segments(f32::NAN, 4096), 1);
        assert_eq!(blurred.blurred(f32::NAN), blurred);
    }
}
