//! The shaded grid: what the hider receives of a grid once it is displaced and shaded, built
//! here from the grid, its shading and the camera (projection, back-face culling, AOVs, bounds),
//! so the bucket scheduler only hands grids on.

use glam::{Mat3, Vec3};

use super::motion::{MotionTrack, View};
use crate::camera::Camera;
use crate::grid::Grid;
use crate::math::Rect;
use crate::shading::SurfaceOutput;

/// Which extra channels the render produces per pixel, besides colour, coverage and depth.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Aovs {
    /// World-space shading normal (3 values), facing the camera.
    pub normal: bool,
}

impl Aovs {
    /// Values per vertex, sample and pixel.
    pub fn stride(&self) -> usize {
        if self.normal {
            3
        } else {
            0
        }
    }
}

/// One motion key of a shaded grid: where its vertices are on screen at one time.
#[derive(Debug, Clone)]
pub struct GridKey {
    /// The key's time in seconds.
    pub time: f32,
    /// Raster x, y and camera depth of every vertex.
    pub raster: Vec<Vec3>,
}

/// A grid after shading, as the hider needs it: raster positions and depths per motion key,
/// colour, opacity and AOV values per vertex, and its raster bounds.
#[derive(Debug)]
pub struct ShadedGrid {
    /// Micropolygons along u.
    pub nu: usize,
    /// Micropolygons along v.
    pub nv: usize,
    /// The vertices on screen at each motion key, times ascending (at least one). A grid that
    /// does not move is sampled at its first key; motion blur reads them all.
    pub keys: Vec<GridKey>,
    /// Outgoing radiance per vertex.
    pub color: Vec<Vec3>,
    /// Outgoing radiance per vertex of the grid's inside, for a double-sided grid that turns
    /// within the shutter (empty otherwise; `color` is then its outside's): a sample that sees
    /// a micropolygon's triangle show its inside takes it ([`ShadedGrid::outside_winding`]),
    /// so the limb an orbiting camera brings into view is seen from the side it shows then.
    pub back_color: Vec<Vec3>,
    /// AOV values per vertex of the inside (`aov_stride` each; empty when `back_color` is):
    /// the normal turned to the inside.
    pub back_aov: Vec<f32>,
    /// For a grid with an inside (`back_color`), the sign of twice the raster area of its
    /// micropolygons' triangles (a, b, d) and (a, d, c) where they show the camera their
    /// outside, the side the geometric normal points to (0 for a grid without).
    pub outside_winding: f32,
    /// Opacity per vertex: what the alpha test compares, and (when `transparent`) what the
    /// A-buffer composites.
    pub opacity: Vec<Vec3>,
    /// Alpha test: a sample where the interpolated mean opacity is below this misses, and one
    /// where it is not sees the surface opaque.
    pub cutoff: Option<f32>,
    /// Whether any vertex is transparent (an opacity channel below 1, with no alpha test):
    /// only then does the hider interpolate opacity, and keep lists where it is below the
    /// buffer's opacity threshold (which the scene sets, so the grid cannot know it).
    /// Transparent grids never count as occluders.
    pub transparent: bool,
    /// The object the grid belongs to (the A-buffer takes a transparent point at the depth of
    /// one of the same object's already in the list for the same surface point, hit twice on
    /// a shared edge).
    pub object: u32,
    /// Micropolygons not rendered (back faces of single-sided surfaces), `nu · nv` of them in
    /// row order, or empty when all are.
    pub culled: Vec<bool>,
    /// Extra channels per vertex (`aov_stride` values each), e.g. the world-space normal.
    pub aov: Vec<f32>,
    /// Values per vertex in `aov`.
    pub aov_stride: usize,
    /// Raster bound of every vertex at every key: what the grid covers over the shutter.
    pub bound: Rect,
    /// `bound` grown by the largest circle of confusion of its vertices (equal to `bound`
    /// through a pinhole): what it may cover through the lens.
    pub lens_bound: Rect,
    /// Nearest depth of any vertex at any key.
    pub depth_min: f32,
    /// For a grid sampled still (not `needs_5d`), the bound of each [`TILE`] × [`TILE`] block
    /// of its micropolygons, blocks row by row (empty for a moving grid): a bucket skips the
    /// blocks outside its region instead of bounding each of their micropolygons (a grid
    /// spans several buckets, and each sees only its part).
    pub tiles: Vec<TileBound>,
    /// Whether the hider must place samples in time or on the lens: the keys differ, or the
    /// camera has a lens. Otherwise the first key is sampled alone (the fast path).
    pub needs_5d: bool,
    /// The vertices over the shutter, for the five-dimensional sampler (when `needs_5d`).
    pub track: Option<MotionTrack>,
}

/// Micropolygons along each side of a block of [`ShadedGrid::tiles`].
pub const TILE: usize = 4;

/// What a block of a still grid's micropolygons covers: its vertices' raster bound and depths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileBound {
    /// Raster bound of the block's vertices.
    pub rect: Rect,
    /// Nearest depth of the block's vertices.
    pub near: f32,
    /// Farthest depth of the block's vertices.
    pub far: f32,
}

/// The bounds of the [`TILE`] × [`TILE`] blocks of micropolygons of an `nu` × `nv` grid whose
/// vertices are at `raster` (see [`ShadedGrid::tiles`]).
pub fn tile_bounds(raster: &[Vec3], nu: usize, nv: usize) -> Vec<TileBound> {
    let (tu, tv) = (nu.div_ceil(TILE), nv.div_ceil(TILE));
    let mut tiles = Vec::with_capacity(tu * tv);
    for tj in 0..tv {
        for ti in 0..tu {
            let mut tile = TileBound {
                rect: Rect::EMPTY,
                near: f32::INFINITY,
                far: f32::NEG_INFINITY,
            };
            for p in block_vertices(nu, nv, ti, tj).map(|k| raster[k]) {
                tile.rect = tile.rect.include(p.truncate());
                (tile.near, tile.far) = (tile.near.min(p.z), tile.far.max(p.z));
            }
            tiles.push(tile);
        }
    }
    tiles
}

/// The vertices of block (`ti`, `tj`) of the [`TILE`] × [`TILE`] blocks of micropolygons of an
/// `nu` × `nv` grid (its micropolygons' corners, as indices of the grid's vertices): what a
/// block's bound is made from, for still grids ([`tile_bounds`]) and moving ones alike.
pub fn block_vertices(nu: usize, nv: usize, ti: usize, tj: usize) -> impl Iterator<Item = usize> {
    let columns = ti * TILE..=((ti + 1) * TILE).min(nu);
    (tj * TILE..=((tj + 1) * TILE).min(nv))
        .flat_map(move |j| columns.clone().map(move |i| j * (nu + 1) + i))
}

/// Where a grid may be seen over its keys: what the hider bounds it by, and what the
/// hidden-grid test asks of a diced grid before shading it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeysExtent {
    /// Raster bound of every vertex at every key (positions between keys are interpolated,
    /// so they lie inside it).
    pub bound: Rect,
    /// `bound` grown by the largest circle of confusion of its vertices: what it may cover
    /// through the lens.
    pub lens_bound: Rect,
    /// Nearest depth of any vertex at any key.
    pub depth_min: f32,
}

impl KeysExtent {
    /// The extent of a grid whose vertices are at `rasters` (one slice per key), seen through
    /// `camera`.
    pub fn new<'a>(rasters: impl Iterator<Item = &'a [Vec3]> + Clone, camera: &Camera) -> Self {
        let all = || rasters.clone().flatten();
        let bound = all().fold(Rect::EMPTY, |r, p| r.include(p.truncate()));
        let depth_min = all().fold(f32::INFINITY, |m, p| m.min(p.z));
        let coc = all().fold(0.0f32, |m, p| m.max(camera.coc_radius_px(p.z)));
        KeysExtent {
            bound,
            lens_bound: bound.expanded(coc),
            depth_min,
        }
    }
}

/// A grid's vertices projected at each of its keys, the shading key first, and where they
/// reach: what shading's footprints, the hidden-grid test and the hider all need, made once.
#[derive(Debug, Clone)]
pub struct ProjectedKeys {
    /// Raster positions and depths per key ([`project`]).
    pub rasters: Vec<Vec<Vec3>>,
    /// Their extent.
    pub extent: KeysExtent,
}

impl ProjectedKeys {
    /// `grid`'s keys seen through `camera`.
    pub fn new(grid: &Grid, camera: &Camera) -> ProjectedKeys {
        let rasters: Vec<Vec<Vec3>> = std::iter::once(&grid.p)
            .chain(&grid.motion_p)
            .map(|p| project(p, camera))
            .collect();
        let extent = KeysExtent::new(rasters.iter().map(Vec::as_slice), camera);
        ProjectedKeys { rasters, extent }
    }

    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        self.rasters.iter().map(|r| r.len() * 12).sum()
    }
}

/// Raster x, y and camera depth of camera-space points in front of the eye plane (what
/// shading's texture footprints are measured in, and the shading key of a grid).
pub fn project(points: &[Vec3], camera: &Camera) -> Vec<Vec3> {
    points.iter().map(|&p| camera.project(p)).collect()
}

impl ShadedGrid {
    /// The hider's view of `grid`, shaded as `surface` says, through `camera`. `projected`
    /// holds the grid's keys already projected (as shading and the hidden-grid test needed
    /// them); `view` is how the hider
    /// places samples in time and on the lens; `times` are the keys' times (one per key);
    /// `aovs` says which extra channels to carry.
    pub fn new(
        grid: &Grid,
        projected: ProjectedKeys,
        surface: SurfaceOutput,
        camera: &Camera,
        view: &View,
        times: &[f32],
        aovs: Aovs,
    ) -> ShadedGrid {
        let culled = if surface.cull_back_faces {
            grid.back_faces(camera.is_orthographic())
        } else {
            Vec::new()
        };
        let ProjectedKeys { rasters, extent } = projected;
        debug_assert_eq!(rasters.len(), 1 + grid.motion_p.len(), "a raster per key");
        let time = |k: usize| times.get(k).copied().unwrap_or(camera.shading_time);
        let mut keys: Vec<GridKey> = rasters
            .into_iter()
            .enumerate()
            .map(|(k, raster)| GridKey {
                time: time(k),
                raster,
            })
            .collect();
        let two_sided = !surface.back_color.is_empty();
        let outside_winding = if two_sided {
            outside_winding(grid, camera)
        } else {
            0.0
        };
        // The hider reads the keys in time order.
        keys.sort_by(|a, b| a.time.total_cmp(&b.time));
        let moving = keys[1..].iter().any(|k| k.raster != keys[0].raster);
        let needs_5d = moving || camera.lens.is_some();
        let track = needs_5d.then(|| MotionTrack::new(&keys, grid.nu, grid.nv, view));
        let transparent =
            surface.cutoff.is_none() && surface.opacity.iter().any(|o| o.min_element() < 1.0);
        // A single-sided surface shows only its outside; a grid with two sides keeps its
        // outside's AOVs with its colour, and its inside's are turned the other way.
        let aov = aov_values(grid, camera, aovs, two_sided || surface.cull_back_faces);
        let back_aov = if two_sided {
            aov.iter().map(|v| -v).collect()
        } else {
            Vec::new()
        };
        ShadedGrid {
            nu: grid.nu,
            nv: grid.nv,
            transparent,
            object: grid.object,
            color: surface.color,
            back_color: surface.back_color,
            back_aov,
            outside_winding,
            opacity: surface.opacity,
            cutoff: surface.cutoff,
            culled,
            aov,
            aov_stride: aovs.stride(),
            bound: extent.bound,
            lens_bound: extent.lens_bound,
            depth_min: extent.depth_min,
            tiles: if needs_5d {
                Vec::new()
            } else {
                tile_bounds(&keys[0].raster, grid.nu, grid.nv)
            },
            needs_5d,
            track,
            keys,
        }
    }

    /// The colours and AOV values of the side a sample sees: the grid's own (for a grid with
    /// two sides, its outside's), or (`back`) its inside's ([`ShadedGrid::back_color`]).
    pub fn side(&self, back: bool) -> (&[Vec3], &[f32]) {
        if back {
            (&self.back_color, &self.back_aov)
        } else {
            (&self.color, &self.aov)
        }
    }

    /// Raster positions at the first key: where a grid that does not move is sampled.
    pub fn still_raster(&self) -> &[Vec3] {
        &self.keys[0].raster
    }

    /// Bytes held, for the memory statistics.
    pub fn bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self
                .keys
                .iter()
                .map(|k| std::mem::size_of::<GridKey>() + k.raster.len() * 12)
                .sum::<usize>()
            + (self.color.len() + self.back_color.len()) * 12
            + self.opacity.len() * 12
            + self.culled.len()
            + (self.aov.len() + self.back_aov.len()) * 4
            + self.tiles.len() * std::mem::size_of::<TileBound>()
            + self.track.as_ref().map_or(0, MotionTrack::bytes)
    }
}

/// The extra channels of every vertex: the world-space shading normal, turned towards the eye,
/// or (`outside`) put on the surface's outside, the geometric normal's side.
fn aov_values(grid: &Grid, camera: &Camera, aovs: Aovs, outside: bool) -> Vec<f32> {
    let mut aov = Vec::new();
    if aovs.normal {
        let to_world = Mat3::from_mat4(camera.camera_to_world);
        aov.reserve(grid.len() * 3);
        for ((n, ng), p) in grid.n.iter().zip(&grid.ng).zip(&grid.p) {
            let side = if outside {
                *ng
            } else if camera.is_orthographic() {
                -Vec3::Z
            } else {
                -*p
            };
            let n = if n.dot(side) < 0.0 { -*n } else { *n };
            aov.extend_from_slice(&(to_world * n).normalize_or_zero().to_array());
        }
    }
    aov
}

/// [`ShadedGrid::outside_winding`] of `grid` seen through `camera`: whether its triangles'
/// windings follow its geometric normals, by a vote of every triangle in camera space (so a
/// grid seen edge-on decides as well as one seen square-on), times how projecting turns a
/// winding that faces the eye ([`facing_winding`]).
fn outside_winding(grid: &Grid, camera: &Camera) -> f32 {
    let w = grid.nu + 1;
    let p = &grid.p;
    let mut vote = 0.0f64;
    for j in 0..grid.nv {
        for i in 0..grid.nu {
            let a = j * w + i;
            let (b, c, d) = (a + 1, a + w, a + w + 1);
            for [x, y, z] in [[a, b, d], [a, d, c]] {
                let winding = (p[y] - p[x]).cross(p[z] - p[x]);
                vote += f64::from(winding.dot(grid.ng[x] + grid.ng[y] + grid.ng[z]));
            }
        }
    }
    let follows = if vote < 0.0 { -1.0 } else { 1.0 };
    follows * facing_winding(camera)
}

/// The sign of twice the raster area of a triangle (a, b, c) whose (b − a) × (c − a) faces the
/// eye, as `camera` projects it.
fn facing_winding(camera: &Camera) -> f32 {
    // At depth 1, (0, 0), (0, 1), (1, 0): the winding (0, 0, −1) faces the eye at the origin
    // (and along −z, orthographically).
    let at = |x: f32, y: f32| camera.project(Vec3::new(x, y, 1.0)).truncate();
    let (a, b, c) = (at(0.0, 0.0), at(0.0, 1.0), at(1.0, 0.0));
    if (b - a).perp_dot(c - a) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Attributes, BilinearPatch, DiceRate};
    use glam::{Mat3, Vec2};

    /// A 2 m square 5 m in front of `camera`, turned by `turn` radians about the vertical axis
    /// through its centre (0: square-on, π/2: edge-on), diced 4 × 4.
    fn square(turn: f32, camera: &Camera) -> Grid {
        let r = Mat3::from_rotation_y(turn);
        let c = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
            .map(|(x, y)| r * Vec3::new(x, y, 0.0) + Vec3::new(0.0, 0.0, 5.0));
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
        BilinearPatch::new(vec![c], None, attr, camera, DiceRate::new(1.0)).dice(4, 4)
    }

    #[test]
    fn the_outside_winding_is_the_one_a_triangle_facing_the_eye_has_at_every_turn() {
        let camera = Camera::test_perspective(64, 64, 60.0);
        let square_on = square(0.0, &camera);
        let winding = outside_winding(&square_on, &camera);
        // Square-on, the triangle (a, b, d) of the first micropolygon winds as the outside
        // winding says exactly when its geometric normal faces the eye.
        let raster = project(&square_on.p, &camera);
        let at = |k: usize| raster[k].truncate();
        let area = (at(1) - at(0)).perp_dot(at(6) - at(0));
        let faces = square_on.ng[0].dot(-square_on.p[0]) > 0.0;
        assert_eq!(winding * area > 0.0, faces);
        // Turned through edge-on and past it, the square keeps its outside's winding, edge-on
        // too (where every raster area is about zero).
        for turn in [0.7, std::f32::consts::FRAC_PI_2, 2.2, 3.0] {
            assert_eq!(
                outside_winding(&square(turn, &camera), &camera),
                winding,
                "{turn}"
            );
        }
    }
}
