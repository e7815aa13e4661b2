//! The displacement pass: moves grid vertices before surface shading sees them.
//!
//! [`Displacement`] is the displacement counterpart of [`super::SurfaceShader`]: it too takes
//! a whole grid and writes one value per vertex (here, how far to move it along its normal).
//! [`DisplacementMap`] is the built-in one, a material's `displacement`.

use glam::{Quat, Vec2, Vec3};
use reyes_scene::{Channel, DisplacementDesc};

use crate::grid::Grid;
use crate::texture::{footprints, SlotKind, Texture, TextureCache};

/// A displacement shader: how far to move each vertex of a grid along its normal.
pub trait Displacement: Send + Sync + std::fmt::Debug {
    /// The most the shader ever moves a point, in camera-space units; primitive bounds are
    /// grown by it so displaced geometry is never culled or bucketed wrongly.
    fn bound(&self) -> f32;
    /// Writes the displacement of every vertex of `grid` into `amount` (same length).
    fn displace(&self, grid: &Grid, amount: &mut [f32]);
}

/// A material's displacement: `offset + scale × (texture value or amount)` along the normal,
/// converted from object-space units to camera space by the object's scale.
#[derive(Debug, Clone)]
pub struct DisplacementMap {
    amount: f32,
    texture: Option<Texture>,
    scale: f32,
    offset: f32,
    /// Camera-space units per object-space unit.
    units: f32,
    bound: f32,
}

impl DisplacementMap {
    /// The displacement `d` of material `material` on an object whose object-to-camera
    /// transform scales lengths by `units` (its largest axis scale for a non-uniform one); its
    /// texture is loaded through `cache` (an unreadable one leaves `amount`, with a warning).
    pub fn new(
        d: &DisplacementDesc,
        units: f32,
        cache: &mut TextureCache,
        material: &str,
    ) -> DisplacementMap {
        let kind = SlotKind {
            color: false,
            channel: Some(Channel::R),
        };
        DisplacementMap {
            amount: d.amount,
            texture: d
                .texture
                .as_ref()
                .and_then(|t| cache.bind(t, kind, material)),
            scale: d.scale,
            offset: d.offset,
            units,
            bound: d.bound * units,
        }
    }
}

impl Displacement for DisplacementMap {
    fn bound(&self) -> f32 {
        self.bound
    }

    fn displace(&self, grid: &Grid, amount: &mut [f32]) {
        let to_camera = |v: f32| (self.offset + self.scale * v) * self.units;
        match &self.texture {
            None => amount.fill(to_camera(self.amount)),
            Some(t) => {
                let st = grid
                    .s
                    .iter()
                    .zip(&grid.t)
                    .map(|(&s, &t)| Vec2::new(s, t))
                    .collect();
                let fp = footprints(st, grid.nu, grid.nv, &[]);
                for (a, v) in amount.iter_mut().zip(t.scalar_grid(&fp)) {
                    *a = to_camera(v);
                }
            }
        }
    }
}

/// Moves `grid` along its shading normals by `shader`, keeps its boundary on the shared
/// edges' polylines, and recomputes the normals from the moved positions. Every motion key
/// moves by the same amount along its own normal: the shading key's normal turned as the
/// surface turned between the keys (measured by the normals of the grid's positions at each
/// key). A move past the shader's declared bound is clamped to it, so the surface never leaves
/// the bound that culled and bucketed it (a part poking out could otherwise be judged hidden
/// before it was diced, or miss a bucket). Returns how far the largest move asked to go past
/// the bound (0 when it stayed inside), for the statistics to warn about.
pub fn displace(grid: &mut Grid, shader: &dyn Displacement) -> f32 {
    let mut amount = vec![0.0; grid.p.len()];
    shader.displace(grid, &mut amount);
    // A shader's bound is a size: a negative (or NaN) one bounds nothing.
    let bound = shader.bound().max(0.0);
    let largest = amount.iter().fold(0.0f32, |m, a| m.max(a.abs()));
    if largest > bound {
        for a in &mut amount {
            *a = a.clamp(-bound, bound);
        }
    }
    // Along the shading normal, as RenderMan displaces: with a mesh's vertex normals the
    // vertices its faces share move alike.
    let n = grid.n.clone();
    if !grid.motion_p.is_empty() {
        let open = grid.difference_normals(&grid.p);
        let keys: Vec<Vec<Vec3>> = grid
            .motion_p
            .iter()
            .map(|p| grid.difference_normals(p))
            .collect();
        for (key, key_normals) in grid.motion_p.iter_mut().zip(keys) {
            for (i, p) in key.iter_mut().enumerate() {
                let (a, b) = (open[i], key_normals[i]);
                let turned = if a == Vec3::ZERO || b == Vec3::ZERO {
                    n[i]
                } else {
                    Quat::from_rotation_arc(a, b) * n[i]
                };
                *p += turned * amount[i];
            }
        }
    }
    for (i, a) in amount.iter().enumerate() {
        grid.p[i] += n[i] * *a;
    }
    grid.follow_boundary_polylines();
    grid.recompute_normals_from_positions();
    (largest - bound).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::primitives::{Attributes, BilinearPatch, DiceRate};
    use glam::{Vec2, Vec3};

    /// A ripple along u: a stand-in for the shaders the shading work will bring.
    #[derive(Debug)]
    struct Ripple(f32);

    impl Displacement for Ripple {
        fn bound(&self) -> f32 {
            self.0
        }
        fn displace(&self, grid: &Grid, amount: &mut [f32]) {
            for (a, u) in amount.iter_mut().zip(&grid.u) {
                *a = self.0 * (u * std::f32::consts::PI).sin();
            }
        }
    }

    /// Waves along y: varies along a vertical shared edge.
    #[derive(Debug)]
    struct WaveInY;

    impl Displacement for WaveInY {
        fn bound(&self) -> f32 {
            0.2
        }
        fn displace(&self, grid: &Grid, amount: &mut [f32]) {
            for (a, p) in amount.iter_mut().zip(&grid.p) {
                *a = 0.2 * (7.0 * p.y).sin();
            }
        }
    }

    #[test]
    fn a_finely_diced_neighbour_stays_on_the_coarse_sides_boundary() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let quad = |x0: f32| {
            let c = [
                Vec3::new(x0, -1.0, 5.0),
                Vec3::new(x0 + 2.0, -1.0, 5.0),
                Vec3::new(x0, 1.0, 5.0),
                Vec3::new(x0 + 2.0, 1.0, 5.0),
            ];
            let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
            // A large shading rate gives the shared edge (x = 1) only a few segments.
            BilinearPatch::new(vec![c], None, attr, &cam, DiceRate::new(100.0))
        };
        let (left, right) = (quad(-1.0), quad(1.0));
        let segments = left.edges[1].required_segments() as usize;
        assert!((2..=8).contains(&segments), "{segments} segments");
        // The left patch meets the edge with exactly its polyline, the right one 4× finer.
        let mut coarse = left.dice(segments, segments);
        let mut fine = right.dice(4 * segments, 4 * segments);
        assert!(fine.polylines[3]
            .iter()
            .enumerate()
            .all(|(k, &i)| i == 4 * k));
        displace(&mut coarse, &WaveInY);
        displace(&mut fine, &WaveInY);
        let w = (coarse.nu + 1, fine.nu + 1);
        for j in 0..=fine.nv {
            // Fine vertex j of side u = 0 against the coarse side u = 1 at the same height.
            let at = fine.p[j * w.1];
            let x = j as f32 / 4.0;
            let (k, f) = (x.floor() as usize, x.fract());
            let a = coarse.p[k * w.0 + coarse.nu];
            let b = coarse.p[(k + 1).min(coarse.nv) * w.0 + coarse.nu];
            let on_coarse = a.lerp(b, f);
            assert!(
                (at - on_coarse).length() < 1e-5,
                "vertex {j}: {at} is off the coarse boundary ({on_coarse})"
            );
        }
        // And the wave did move the fine grid's interior off the plane.
        assert!(fine.p.iter().any(|p| (p.z - 5.0).abs() > 0.1));
    }

    #[test]
    fn a_constant_displacement_map_moves_by_offset_plus_scaled_amount_in_camera_units() {
        let desc = DisplacementDesc {
            amount: 0.5,
            texture: None,
            scale: 2.0,
            offset: 0.25,
            bound: 1.5,
        };
        let map = DisplacementMap::new(&desc, 3.0, &mut TextureCache::default(), "m");
        assert_eq!(map.bound(), 4.5);
        let g = Grid {
            p: vec![glam::Vec3::ZERO; 4],
            nu: 1,
            nv: 1,
            ..Grid::default()
        };
        let mut amount = vec![0.0; 4];
        map.displace(&g, &mut amount);
        assert_eq!(amount, vec![(0.25 + 2.0 * 0.5) * 3.0; 4]);
    }

    #[test]
    fn every_motion_key_moves_along_its_own_turned_normal() {
        // A square facing the eye at shutter open, turned a quarter turn about y by close: the
        // closing key moves along x where the opening one moves along z.
        let cam = Camera::test_perspective(64, 64, 60.0);
        let open = [
            Vec3::new(-1.0, -1.0, 5.0),
            Vec3::new(1.0, -1.0, 5.0),
            Vec3::new(-1.0, 1.0, 5.0),
            Vec3::new(1.0, 1.0, 5.0),
        ];
        let turn = glam::Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0))
            * glam::Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2)
            * glam::Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0));
        let close = open.map(|p| turn.transform_point3(p));
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
        let patch = BilinearPatch::new(vec![open, close], None, attr, &cam, DiceRate::new(1.0));
        let mut g = patch.dice(4, 4);
        let before = (g.p.clone(), g.motion_p[0].clone());
        displace(&mut g, &Ripple(0.25));
        for i in 0..g.p.len() {
            let moved_open = g.p[i] - before.0[i];
            let moved_close = g.motion_p[0][i] - before.1[i];
            // The same distance, turned as the square turned.
            assert!((moved_open.length() - moved_close.length()).abs() < 1e-5);
            let want = turn.transform_vector3(moved_open);
            assert!(
                (moved_close - want).length() < 1e-4,
                "{moved_close} vs {want}"
            );
        }
    }

    #[test]
    fn displacement_moves_along_the_normal_and_tilts_it() {
        let cam = Camera::test_perspective(64, 64, 60.0);
        let c = [
            Vec3::new(-1.0, -1.0, 5.0),
            Vec3::new(1.0, -1.0, 5.0),
            Vec3::new(-1.0, 1.0, 5.0),
            Vec3::new(1.0, 1.0, 5.0),
        ];
        let attr = Attributes::new(0, [0.0, 1.0, 0.0, 1.0], [Vec2::ZERO; 4], false);
        let mut g = BilinearPatch::new(vec![c], None, attr, &cam, DiceRate::new(1.0)).dice(8, 8);
        let before = g.p.clone();
        let excess = displace(&mut g, &Ripple(0.25));
        assert_eq!(excess, 0.0);
        // The middle column (u = ½) moved the full 0.25 along the normal (±z).
        let mid = 4 * 9 + 4;
        assert!(((g.p[mid] - before[mid]).length() - 0.25).abs() < 1e-5);
        // Normals tilt: at u = ¼ the surface slopes, so the normal has an x component.
        assert!(g.n[4 * 9 + 2].x.abs() > 0.1, "{}", g.n[4 * 9 + 2]);
        // A shader that exceeds its bound is reported, and clamped to the bound.
        #[derive(Debug)]
        struct Liar;
        impl Displacement for Liar {
            fn bound(&self) -> f32 {
                0.1
            }
            fn displace(&self, _: &Grid, amount: &mut [f32]) {
                amount.fill(0.3);
            }
        }
        let before = g.p.clone();
        assert!((displace(&mut g, &Liar) - 0.2).abs() < 1e-6);
        assert!(((g.p[mid] - before[mid]).length() - 0.1).abs() < 1e-5);
    }
}
