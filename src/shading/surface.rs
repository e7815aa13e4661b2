//! The surface shader interface: a shader turns a whole grid into colour and opacity per
//! vertex.
//!
//! Shaders work on grids, not points, as RenderMan's do: the grid's structure-of-arrays
//! ([`Grid`]: P, N, Ng, dPdu, dPdv, u, v, s, t, du, dv, vertex colours, a second st set) comes
//! in and one value per vertex goes out, so loops run over contiguous arrays and derivatives
//! come from neighbouring vertices (see [`crate::texture::footprints`] for texture
//! footprints). Everything is in camera space: the eye is at the origin looking down +z (or
//! along +z from everywhere, for an orthographic camera). The built-in materials
//! ([`super::StandardSurface`]) are implemented on this trait, and so can a user's shader be —
//! `examples/custom_shader.rs` renders with one; [`crate::scene::Scene::set_surface`] installs
//! it. Its displacement counterpart is [`super::Displacement`], run before it on the same grid.

use glam::{Vec2, Vec3};

use super::Light;
use crate::grid::Grid;

/// What a surface shader sees besides the grid: the lights and the view.
#[derive(Debug, Clone, Copy)]
pub struct ShadingContext<'a> {
    /// The scene's lights, in camera space. A shader asks each one with
    /// [`Light::illuminate`] for the direction towards it and the irradiance it delivers.
    pub lights: &'a [Light],
    /// The camera is orthographic: the view direction is −z everywhere, not −P.
    pub orthographic: bool,
    /// Raster position (x, y in pixels, camera depth) of every grid vertex, for filter
    /// footprints measured in pixels; may be empty (then grid steps are the footprints).
    pub raster: &'a [Vec3],
    /// Which side of the surface to shade at each vertex.
    pub side: Side,
}

/// Which side of a surface shading lights: the normal it turns each vertex's shading normal to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The side each vertex shows the eye (by its geometric normal): what the camera sees of
    /// a double-sided grid that does not turn within the shutter.
    Facing,
    /// The side the geometric normal points to, whichever way it faces the eye (a
    /// single-sided surface's only side).
    Outside,
    /// The other side. A double-sided grid that turns within the shutter is shaded on both,
    /// and each sample takes the one its micropolygon's triangle shows at the sample's time:
    /// a vertex near the limb then has the colour of the side the camera sees there, not of
    /// the one it showed at the shading key.
    Inside,
}

impl ShadingContext<'_> {
    /// Unit vector from the grid vertex at `p` towards the eye.
    #[inline]
    pub fn to_eye(&self, p: Vec3) -> Vec3 {
        if self.orthographic {
            -Vec3::Z
        } else {
            (-p).normalize_or_zero()
        }
    }
}

/// What a surface shader writes, one entry per grid vertex.
#[derive(Debug, Clone, Default)]
pub struct SurfaceOutput {
    /// Outgoing radiance towards the eye (RenderMan's `Ci`, not premultiplied).
    pub color: Vec<Vec3>,
    /// Opacity (RenderMan's `Oi`; 1 is opaque), carried to the hider.
    pub opacity: Vec<Vec3>,
    /// Alpha testing: the surface is absent wherever opacity (its mean over r, g, b,
    /// interpolated across the micropolygon) is below this (glTF's MASK `alphaCutoff`).
    pub cutoff: Option<f32>,
    /// Micropolygons facing away from the eye are not rendered (single-sided surfaces).
    pub cull_back_faces: bool,
    /// Set by [`shade_grid`], not the shader: for a double-sided grid that turns within the
    /// shutter ([`Grid::turns_within_shutter`]), the colour of each vertex's inside
    /// ([`Side::Inside`]; `color` is then its outside's), empty otherwise. The hider gives it
    /// to the samples that see a micropolygon's inside.
    pub back_color: Vec<Vec3>,
}

/// What a shader promises about every grid it will shade, so the renderer can skip grids that
/// cannot be seen before paying for their shading. The default promises nothing, which is
/// always safe.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CoverageHint {
    /// Its output always sets [`SurfaceOutput::cull_back_faces`]: a grid wholly facing away
    /// from the eye shows nothing.
    pub single_sided: bool,
    /// Its output is always fully opaque (opacity 1, no alpha test): what it covers hides what
    /// is behind it.
    pub opaque: bool,
}

/// A surface shader: colour and opacity for every vertex of a grid.
pub trait SurfaceShader: Send + Sync + std::fmt::Debug {
    /// Shades every vertex of `grid` under `ctx`, filling `out`'s `color` and `opacity` (each
    /// `grid.len()` long) and its coverage rules.
    fn shade(&self, grid: &Grid, ctx: &ShadingContext, out: &mut SurfaceOutput);

    /// What may be assumed of this shader's output before shading (see [`CoverageHint`]);
    /// nothing unless the shader says so.
    fn coverage_hint(&self) -> CoverageHint {
        CoverageHint::default()
    }

    /// The opacity shadow rays see at texture coordinates `st` (set 0) where the vertex
    /// colours' alpha is `alpha` (1 on a surface without them), by the rules `shade` follows
    /// (texture alpha, vertex alpha, an alpha test's cut-out); `None` where that is the
    /// object's constant material opacity (no texture, no alpha test, and alpha 1 or ignored).
    /// Shadow rays ask only objects that answer for some `st` at alpha 1, or at alpha 0.
    fn shadow_opacity(&self, _st: Vec2, _alpha: f32) -> Option<Vec3> {
        None
    }
}

/// Shades `grid` with `shader`, checking the output's lengths (a shader that writes too few
/// values gets black, opaque vertices rather than a panic later). `ctx.side` is
/// [`Side::Facing`]; a double-sided grid that turns within the shutter is shaded on its outside
/// and then its inside instead ([`SurfaceOutput::back_color`]).
pub fn shade_grid(grid: &Grid, shader: &dyn SurfaceShader, ctx: &ShadingContext) -> SurfaceOutput {
    let shade = |side: Side| {
        let mut out = SurfaceOutput::default();
        shader.shade(grid, &ShadingContext { side, ..*ctx }, &mut out);
        out.color.resize(grid.len(), Vec3::ZERO);
        out.opacity.resize(grid.len(), Vec3::ONE);
        out
    };
    if shader.coverage_hint().single_sided || !grid.turns_within_shutter(ctx.orthographic) {
        return shade(Side::Facing);
    }
    let mut outside = shade(Side::Outside);
    if outside.cull_back_faces {
        // Single-sided after all (its hint did not promise it): the camera sees the front.
        return shade(Side::Facing);
    }
    outside.back_color = shade(Side::Inside).color;
    outside
}
