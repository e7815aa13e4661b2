//! Lane-Carpenter's split-or-dice test, kept apart from splitting and dicing themselves.

use crate::camera::Camera;
use crate::math::Rect;
use crate::primitives::{DiceRate, Primitive, SplitDirection};

/// What to do with a primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// Nothing of it can be seen: drop it.
    Cull,
    /// Too big (or crossing the eye plane, when `eye_split`): cut it in two along `direction`.
    Split {
        /// The parametric direction to halve.
        direction: SplitDirection,
        /// Whether this is a forced split of a primitive crossing the eye plane.
        eye_split: bool,
    },
    /// Small enough: dice it into a grid of `nu` × `nv` micropolygons.
    Dice {
        /// Micropolygons along u.
        nu: u32,
        /// Micropolygons along v.
        nv: u32,
        /// Its raster bound (over the shutter, through the lens), which the decision needed
        /// and the hidden-grid test asks of it before dicing.
        bound: Rect,
    },
}

/// Most splits from an input primitive to a grid. Parameter ranges halve at each split, so 48
/// splits leave pieces 2⁻²⁴ of a patch across in both directions: a primitive still too big
/// then is degenerate (or absurdly large) and is culled rather than split forever.
pub const MAX_SPLIT_DEPTH: u8 = 48;

/// What a grid costs besides its micropolygons, counted in micropolygons shaded and sampled:
/// a triangle is cut into a trapezoid and a smaller triangle only where that saves more
/// micropolygons than this.
pub const GRID_COST_MICROPOLYGONS: u32 = 8;

/// The settings the decision depends on.
#[derive(Debug, Clone)]
pub struct DiceSettings {
    /// The shading rate, as micropolygon edge lengths.
    pub rate: DiceRate,
    /// Most micropolygons per grid.
    pub max_grid_size: u32,
    /// Forced splits allowed for a primitive crossing the eye plane before it is culled.
    pub eye_split_limit: u32,
    /// The raster region whose samples are computed (the image plus the filter's reach).
    pub sample_region: Rect,
}

/// Decides whether `prim` is culled, split or diced, seen through `camera`.
///
/// Micropolygon edges are at most √(shading rate) pixels long: the dice rate along u (v) is the
/// longest projected row (column) of the surface divided by that, rounded up to a whole number
/// (not a power of two), and at least what each side's shared edge requires (a vertex at each
/// of its polyline's, except on an undisplaced triangle's straight sides); a blurred primitive's rate is coarsened by
/// the motion factor ([`DiceRate::blurred`]). Grids over `max_grid_size` split across their
/// longer direction instead.
///
/// An undisplaced triangle diced whole has as many micropolygons in each row as its base
/// needs, up to its apex: twice its area in micropolygons. Cut halfway to the apex (a split
/// along v), its lower half is a trapezoid whose rows shrink only to half the base (4/3 of its
/// area) and its upper half a triangle half the size, cut again while that pays
/// ([`GRID_COST_MICROPOLYGONS`]): the pieces hold about 4/3 of the triangle's area in
/// micropolygons.
pub fn decide(prim: &Primitive, camera: &Camera, settings: &DiceSettings) -> Decision {
    let bound = prim.bound();
    if !bound.is_finite() || camera.depth_culled(&bound) {
        return Decision::Cull;
    }
    let attr = prim.attributes();
    if attr.splits >= MAX_SPLIT_DEPTH || camera.outside_view_volume(&bound, &settings.sample_region)
    {
        return Decision::Cull;
    }
    let Some(raster) = prim.raster_bound(camera) else {
        if u32::from(attr.eye_splits) >= settings.eye_split_limit {
            return Decision::Cull;
        }
        // Cut across the direction in which depth changes most, which separates the part in
        // front of the eye from the part behind it fastest.
        let (du, dv) = prim.depth_variation();
        let direction = if du >= dv {
            SplitDirection::U
        } else {
            SplitDirection::V
        };
        return Decision::Split {
            direction,
            eye_split: true,
        };
    };
    if !raster.overlaps(&settings.sample_region) {
        return Decision::Cull;
    }
    let (lu, lv) = prim.net_lengths(camera);
    let limit = settings.max_grid_size.max(1);
    let e = prim.edges();
    // A grid is displaced at its sides' polyline vertices and moved between them along the
    // polyline, so a displaced grid needs every one as a vertex. An undisplaced triangle draws
    // its straight sides exactly with any vertices on them, so only their ends bind it: its
    // rows towards the apex then follow its height, not its slanted sides' polylines. (Quads
    // keep their sides' vertices: a large floor split into pieces lost the sharpness of a hard
    // spot light's edge on its far pieces without them.)
    let free_sides = attr.displacement_bound <= 0.0 && attr.triangle;
    let needs = |s: usize| {
        if free_sides && e[s].is_straight() {
            1
        } else {
            e[s].required_segments()
        }
    };
    let rate = settings.rate.blurred(prim.blur_px(camera));
    let nu = rate.segments(lu, 1 << 16).max(needs(0)).max(needs(2));
    let nv = rate.segments(lv, 1 << 16).max(needs(1)).max(needs(3));
    if (nu as u64) * (nv as u64) > limit as u64 {
        let direction = if nu >= nv {
            SplitDirection::U
        } else {
            SplitDirection::V
        };
        Decision::Split {
            direction,
            eye_split: false,
        }
    } else if free_sides && prim.is_triangle() && halving_saves(nu, nv) {
        Decision::Split {
            direction: SplitDirection::V,
            eye_split: false,
        }
    } else {
        Decision::Dice {
            nu,
            nv,
            bound: raster,
        }
    }
}

/// Whether a triangle diced at `nu` × `nv` (`nu` along its base) makes more micropolygons than
/// its halves would, cut halfway to its apex, by more than a grid's cost: the trapezoid
/// `nu` × `nv`/2 and the triangle `nu`/2 × `nv`/2.
fn halving_saves(nu: u32, nv: u32) -> bool {
    let half = |n: u32| n.div_ceil(2);
    let halves = nu * half(nv) + half(nu) * half(nv);
    halves + GRID_COST_MICROPOLYGONS < nu * nv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Attributes, BilinearPatch};
    use glam::{Vec2, Vec3};

    /// The micropolygons along u and v of a decision to dice.
    fn rates(d: Decision) -> Option<(u32, u32)> {
        match d {
            Decision::Dice { nu, nv, .. } => Some((nu, nv)),
            _ => None,
        }
    }

    fn settings(w: f32, h: f32) -> DiceSettings {
        DiceSettings {
            rate: DiceRate::new(1.0),
            max_grid_size: 256,
            eye_split_limit: 10,
            sample_region: Rect {
                min: Vec2::ZERO,
                max: Vec2::new(w, h),
            },
        }
    }

    fn quad(cam: &Camera, z0: f32, z1: f32, half: f32) -> Primitive {
        let c = [
            Vec3::new(-half, -half, z0),
            Vec3::new(half, -half, z0),
            Vec3::new(-half, half, z1),
            Vec3::new(half, half, z1),
        ];
        let st = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE];
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], st, false);
        Primitive::Bilinear(BilinearPatch::new(
            vec![c],
            None,
            attr,
            cam,
            DiceRate::new(1.0),
        ))
    }

    #[test]
    fn small_patches_dice_big_ones_split() {
        let cam = Camera::test_perspective(100, 100, 90.0);
        // 0.08 m at 5 m with a 50 px focal length: 0.8 px across → one micropolygon.
        let small = quad(&cam, 5.0, 5.0, 0.04);
        assert_eq!(
            rates(decide(&small, &cam, &settings(100.0, 100.0))),
            Some((1, 1))
        );
        // 2 m at 5 m: 20 px → 20 × 20 = 400 micropolygons > 256: split.
        let big = quad(&cam, 5.0, 5.0, 1.0);
        assert!(matches!(
            decide(&big, &cam, &settings(100.0, 100.0)),
            Decision::Split {
                eye_split: false,
                ..
            }
        ));
        // 1 m: 10 px → 10 × 10 (the shading rate, not the next power of two).
        let mid = quad(&cam, 5.0, 5.0, 0.5);
        let Decision::Dice { bound, .. } = decide(&mid, &cam, &settings(100.0, 100.0)) else {
            panic!("diced");
        };
        assert_eq!(
            Some(bound),
            mid.raster_bound(&cam),
            "the bound it was decided by"
        );
        assert_eq!(
            rates(decide(&mid, &cam, &settings(100.0, 100.0))),
            Some((10, 10))
        );
    }

    #[test]
    fn triangles_dice_by_their_height_in_halves_unless_displaced() {
        let cam = Camera::test_perspective(100, 100, 90.0);
        // A right triangle with 10 px legs, diced from a leg: 10 along it and 10 (its height)
        // towards the apex, not the hypotenuse's 15.
        let (a, b, c) = (
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(1.0, 0.0, 5.0),
            Vec3::new(0.0, 1.0, 5.0),
        );
        let st = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::Y];
        let mut attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], st, false);
        attr.triangle = true;
        let rate = DiceRate::new(1.0);
        let mut tri = Primitive::Bilinear(BilinearPatch::new(
            vec![[a, b, c, c]],
            None,
            attr,
            &cam,
            rate,
        ));
        // Whole, it would be 10 × 10: twice its 50 px² in micropolygons. Cut halfway to the
        // apex, the trapezoid is 10 × 5 and the triangle above it 5 × 5 (25 micropolygons
        // saved), which is too small to pay for another cut.
        let s = settings(100.0, 100.0);
        assert_eq!(
            decide(&tri, &cam, &s),
            Decision::Split {
                direction: SplitDirection::V,
                eye_split: false
            }
        );
        let [trapezoid, top] = tri.split(SplitDirection::V, false, &cam, rate);
        assert_eq!(rates(decide(&trapezoid, &cam, &s)), Some((10, 5)));
        assert_eq!(rates(decide(&top, &cam, &s)), Some((5, 5)));
        // Displaced, its sides need a vertex at each of their polyline's: the hypotenuse's 15.
        tri.attributes_mut().displacement_bound = 0.01;
        assert_eq!(
            rates(decide(&tri, &cam, &settings(100.0, 100.0))),
            Some((10, 15))
        );
    }

    #[test]
    fn eye_splits_are_bounded_then_culled() {
        let cam = Camera::test_perspective(100, 100, 90.0);
        let mut prims = vec![quad(&cam, -1.0, 3.0, 1.0)];
        let mut steps = 0;
        let mut diced = 0;
        while let Some(p) = prims.pop() {
            steps += 1;
            assert!(steps < 100_000, "eye splitting did not terminate");
            match decide(&p, &cam, &settings(100.0, 100.0)) {
                Decision::Cull => {}
                Decision::Dice { .. } => diced += 1,
                Decision::Split {
                    direction,
                    eye_split,
                } => prims.extend(p.split(direction, eye_split, &cam, DiceRate::new(1.0))),
            }
        }
        assert!(diced > 0, "the part in front of the eye is kept");
    }

    #[test]
    fn splitting_stops_at_the_depth_limit() {
        let cam = Camera::test_perspective(100, 100, 90.0);
        let mut p = quad(&cam, 5.0, 5.0, 1.0);
        match &mut p {
            Primitive::Bilinear(b) => b.attr.splits = MAX_SPLIT_DEPTH,
            Primitive::Bicubic(_) => unreachable!(),
        }
        assert_eq!(decide(&p, &cam, &settings(100.0, 100.0)), Decision::Cull);
    }

    #[test]
    fn off_screen_and_behind_are_culled() {
        let cam = Camera::test_perspective(100, 100, 90.0);
        let behind = quad(&cam, -5.0, -4.0, 1.0);
        assert_eq!(
            decide(&behind, &cam, &settings(100.0, 100.0)),
            Decision::Cull
        );
        let far_right = Primitive::Bilinear(BilinearPatch::new(
            vec![[
                Vec3::new(50.0, 0.0, 5.0),
                Vec3::new(51.0, 0.0, 5.0),
                Vec3::new(50.0, 1.0, 5.0),
                Vec3::new(51.0, 1.0, 5.0),
            ]],
            None,
            Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false),
            &cam,
            DiceRate::new(1.0),
        ));
        assert_eq!(
            decide(&far_right, &cam, &settings(100.0, 100.0)),
            Decision::Cull
        );
    }
}
