//! OpenSubdiv's Catmull-Clark rules for reyes, through a thin C++ shim over Debian's
//! `libosd-dev` (OpenSubdiv 3.5, `Far`).
//!
//! [`PatchTable::build`] checks a [`Cage`] (indices in range, no degenerate faces, finite
//! numbers, bounded valence: OpenSubdiv asserts or crashes on some bad input, so nothing
//! unchecked reaches it), builds a `Far::TopologyRefiner` with its creases, corners, holes,
//! boundary rule and face-varying channels (st, vertex colours), refines it feature-adaptively to
//! [`ISOLATION_LEVEL`] and makes a `Far::PatchTable` whose irregular regions get
//! **B-spline-basis end caps**: every patch is a bicubic B-spline patch (16 points, with a
//! boundary mask for the points past a boundary or infinitely sharp crease), so the renderer
//! converts all of them to Bezier. OpenSubdiv's own evaluation and limit stencils are exposed
//! too, for checks.

#![warn(missing_docs)]

mod ffi;

use std::ffi::CStr;
use std::os::raw::{c_char, c_int};
use std::ptr::NonNull;

/// How deep feature-adaptive refinement isolates extraordinary vertices and creases. At level
/// 4 an end-cap patch spans 1/16 of a face edge, so the B-spline end caps' departure from the
/// limit surface is far below a micropolygon at film resolutions, while the patch count stays
/// a few hundred per extraordinary vertex at most.
pub const ISOLATION_LEVEL: u32 = 4;

/// Most vertices a face, and most faces a vertex, may have: beyond this OpenSubdiv's tables
/// grow without bound, so such cages are refused.
pub const MAX_VALENCE: usize = 1024;

/// The subdivision rules a cage carries, as the scene description names them (the shim maps
/// them to OpenSubdiv's `VtxBoundaryInterpolation` and `FVarLinearInterpolation`).
pub use reyes_scene::{FaceVaryingInterpolation, InterpolateBoundary};

/// OpenSubdiv's `Sdc::Options::VtxBoundaryInterpolation` value for `b`.
fn boundary_code(b: InterpolateBoundary) -> c_int {
    match b {
        InterpolateBoundary::None => 0,
        InterpolateBoundary::EdgeOnly => 1,
        InterpolateBoundary::EdgeAndCorner => 2,
    }
}

/// OpenSubdiv's `Sdc::Options::FVarLinearInterpolation` value for `f`.
fn face_varying_code(f: FaceVaryingInterpolation) -> c_int {
    match f {
        FaceVaryingInterpolation::None => 0,
        FaceVaryingInterpolation::CornersOnly => 1,
        FaceVaryingInterpolation::CornersPlus1 => 2,
        FaceVaryingInterpolation::CornersPlus2 => 3,
        FaceVaryingInterpolation::Boundaries => 4,
        FaceVaryingInterpolation::All => 5,
    }
}

/// Face-varying values of `N` floats (texture coordinates, colours): a value table and one
/// index per face-vertex.
#[derive(Debug, Clone, Copy)]
pub struct FaceVarying<'a, const N: usize> {
    /// The values.
    pub values: &'a [[f32; N]],
    /// One index into `values` per face-vertex, face after face.
    pub indices: &'a [u32],
}

/// A Catmull-Clark control cage and its tags, borrowed.
#[derive(Debug, Clone, Copy)]
pub struct Cage<'a> {
    /// Vertex positions.
    pub points: &'a [[f32; 3]],
    /// Vertices of each face (3 or more).
    pub face_vertex_counts: &'a [u32],
    /// Vertex indices, face after face.
    pub face_vertex_indices: &'a [u32],
    /// Crease edges (two vertex indices) and their sharpness (10 or more is infinitely sharp).
    pub creases: &'a [([u32; 2], f32)],
    /// Corner vertices and their sharpness.
    pub corners: &'a [(u32, f32)],
    /// Faces that are holes.
    pub holes: &'a [u32],
    /// Boundary rule.
    pub boundary: InterpolateBoundary,
    /// Face-varying rule of `st` and `colors`.
    pub face_varying_interpolation: FaceVaryingInterpolation,
    /// Texture coordinates, if any.
    pub st: Option<FaceVarying<'a, 2>>,
    /// Vertex colours (RGBA), if any: a channel of their own, refined as `st` is.
    pub colors: Option<FaceVarying<'a, 4>>,
}

/// One patch of the table: a bicubic B-spline patch over a square of a ptex face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Patch {
    /// Indices into [`PatchTable::points`], row-major with u fastest.
    pub cvs: [u32; 16],
    /// The ptex face (a quad face, or one quad of an n-gon) the patch lies in.
    pub ptex_face: u32,
    /// The patch's column and row at `depth` in its ptex face.
    pub u: u32,
    /// See `u`.
    pub v: u32,
    /// Refinement depth.
    pub depth: u32,
    /// Whether the base face is not a quad (its patches are counted from the n-gon's depth).
    pub non_quad_root: bool,
    /// Boundary mask: bit 0 the side v = 0, bit 1 u = 1, bit 2 v = 1, bit 3 u = 0. The control
    /// points beyond a masked side are not used; they are extrapolated from the two rows inside.
    pub boundary: u8,
    /// Whether OpenSubdiv made it as a regular patch (otherwise it is an end cap).
    pub regular: bool,
}

impl Patch {
    /// The patch's square in its ptex face's (s, t) domain: `[s0, s1, t0, t1]`.
    pub fn domain(&self) -> [f32; 4] {
        let frac = 1.0
            / (1u32
                << self
                    .depth
                    .saturating_sub(u32::from(self.non_quad_root))
                    .min(15)) as f32;
        [
            self.u as f32 * frac,
            (self.u + 1) as f32 * frac,
            self.v as f32 * frac,
            (self.v + 1) as f32 * frac,
        ]
    }
}

/// Limit-surface point with its derivatives along the ptex face's s and t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitPoint {
    /// Position.
    pub p: [f32; 3],
    /// ∂P/∂s.
    pub ds: [f32; 3],
    /// ∂P/∂t.
    pub dt: [f32; 3],
}

/// A built patch table with every point its patches use.
pub struct PatchTable {
    raw: NonNull<ffi::OsdMesh>,
    /// How many vertices the cage has.
    cage_points: usize,
    points: Vec<[f32; 3]>,
    patches: Vec<Patch>,
    warnings: Vec<String>,
    /// The shim's face-varying channel of st and of the colours, when the cage has them.
    st_channel: Option<c_int>,
    color_channel: Option<c_int>,
}

// SAFETY: after `build` the C++ objects are only read (const member functions), and OpenSubdiv's
// evaluation of a const PatchTable is thread-safe.
unsafe impl Send for PatchTable {}
unsafe impl Sync for PatchTable {}

impl Drop for PatchTable {
    fn drop(&mut self) {
        // SAFETY: `raw` came from osd_build and is freed once.
        unsafe { ffi::osd_free(self.raw.as_ptr()) }
    }
}

/// The cage as the shim's descriptor takes it, owning its C arrays.
struct Descriptor {
    counts: Vec<c_int>,
    indices: Vec<c_int>,
    crease_pairs: Vec<c_int>,
    crease_weights: Vec<f32>,
    corners: Vec<c_int>,
    corner_weights: Vec<f32>,
    holes: Vec<c_int>,
    /// The face-varying channels (st, then colours, those the cage has).
    fvar: Vec<Channel>,
    num_vertices: c_int,
    boundary: c_int,
    fvar_interpolation: c_int,
}

/// One face-varying channel as the shim takes it.
struct Channel {
    width: c_int,
    values: Vec<f32>,
    indices: Vec<c_int>,
}

impl Descriptor {
    /// The shim's view of the channels, which [`Descriptor::raw`] points into.
    fn channels(&self) -> Vec<ffi::OsdFvarChannel> {
        self.fvar
            .iter()
            .map(|c| ffi::OsdFvarChannel {
                num_values: c.values.len() as c_int / c.width,
                width: c.width,
                values: c.values.as_ptr(),
                indices: c.indices.as_ptr(),
            })
            .collect()
    }

    /// The shim's descriptor, pointing into `self` and into `channels` (from
    /// [`Descriptor::channels`]), which must outlive its use.
    fn raw(&self, channels: &[ffi::OsdFvarChannel]) -> ffi::OsdDesc {
        ffi::OsdDesc {
            num_vertices: self.num_vertices,
            num_faces: self.counts.len() as c_int,
            verts_per_face: self.counts.as_ptr(),
            vert_indices: self.indices.as_ptr(),
            num_creases: self.crease_weights.len() as c_int,
            crease_pairs: self.crease_pairs.as_ptr(),
            crease_weights: self.crease_weights.as_ptr(),
            num_corners: self.corners.len() as c_int,
            corner_indices: self.corners.as_ptr(),
            corner_weights: self.corner_weights.as_ptr(),
            num_holes: self.holes.len() as c_int,
            hole_indices: self.holes.as_ptr(),
            boundary: self.boundary,
            fvar_interpolation: self.fvar_interpolation,
            num_fvar_channels: channels.len() as c_int,
            fvar_channels: channels.as_ptr(),
            isolation_level: ISOLATION_LEVEL as c_int,
        }
    }
}

fn message(buf: &[c_char]) -> String {
    // SAFETY: the shim writes a NUL-terminated string into the buffer (snprintf).
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// Checks `cage` and converts it to the shim's descriptor; the warnings say what was dropped
/// (crease edges that are not edges of the cage) or what OpenSubdiv will treat specially
/// (non-manifold edges become sharp).
fn describe(cage: &Cage) -> Result<(Descriptor, Vec<String>), String> {
    let n = cage.points.len();
    let limit = (i32::MAX / 4) as usize;
    if n == 0 || cage.face_vertex_counts.is_empty() {
        return Err("a subdivision mesh needs points and faces".into());
    }
    if n > limit || cage.face_vertex_indices.len() > limit {
        return Err("too many points or face vertices".into());
    }
    if let Some(i) = cage
        .points
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(format!("point {i} is not finite"));
    }
    let total: u64 = cage.face_vertex_counts.iter().map(|&c| u64::from(c)).sum();
    if total != cage.face_vertex_indices.len() as u64 {
        return Err(format!(
            "the face vertex counts add up to {total} but there are {} indices",
            cage.face_vertex_indices.len()
        ));
    }
    let mut valence = vec![0usize; n];
    let mut edges: std::collections::HashMap<(u32, u32), (u32, u32)> = Default::default();
    let mut start = 0usize;
    for (f, &count) in cage.face_vertex_counts.iter().enumerate() {
        let count = count as usize;
        if !(3..=MAX_VALENCE).contains(&count) {
            return Err(format!(
                "face {f} has {count} vertices (3 to {MAX_VALENCE})"
            ));
        }
        let face = &cage.face_vertex_indices[start..start + count];
        start += count;
        for (k, &v) in face.iter().enumerate() {
            if v as usize >= n {
                return Err(format!(
                    "face {f}: vertex index {v} is out of range: there are {n} points"
                ));
            }
            if face[..k].contains(&v) {
                return Err(format!("face {f} is degenerate: it uses vertex {v} twice"));
            }
            valence[v as usize] += 1;
            if valence[v as usize] > MAX_VALENCE {
                return Err(format!(
                    "vertex {v} is shared by more than {MAX_VALENCE} faces"
                ));
            }
            let w = face[(k + 1) % count];
            let e = edges.entry((v.min(w), v.max(w))).or_default();
            if v < w {
                e.0 += 1
            } else {
                e.1 += 1
            }
        }
    }
    let mut warnings = Vec::new();
    let non_manifold = edges.values().filter(|&&(a, b)| a > 1 || b > 1).count();
    if non_manifold > 0 {
        warnings.push(format!(
            "{non_manifold} non-manifold edge(s) (more than two faces, or faces of opposite \
             orientation): OpenSubdiv treats them as sharp"
        ));
    }
    let mut crease_pairs = Vec::new();
    let mut crease_weights = Vec::new();
    let mut missing = 0;
    for &([a, b], s) in cage.creases {
        if a as usize >= n || b as usize >= n {
            return Err(format!("crease ({a}, {b}): vertex index out of range"));
        }
        if s.is_nan() || s < 0.0 {
            return Err(format!("crease ({a}, {b}): sharpness {s} is not ≥ 0"));
        }
        if !edges.contains_key(&(a.min(b), a.max(b))) {
            missing += 1;
            continue;
        }
        crease_pairs.extend([a as c_int, b as c_int]);
        crease_weights.push(s.min(10.0));
    }
    if missing > 0 {
        warnings.push(format!(
            "{missing} crease edge(s) are not edges of the mesh: ignored"
        ));
    }
    let mut corners = Vec::new();
    let mut corner_weights = Vec::new();
    for &(v, s) in cage.corners {
        if v as usize >= n {
            return Err(format!("corner {v}: vertex index out of range"));
        }
        if s.is_nan() || s < 0.0 {
            return Err(format!("corner {v}: sharpness {s} is not ≥ 0"));
        }
        corners.push(v as c_int);
        corner_weights.push(s.min(10.0));
    }
    let faces = cage.face_vertex_counts.len();
    let mut holes = Vec::new();
    for &h in cage.holes {
        if h as usize >= faces {
            return Err(format!("hole {h}: there are {faces} faces"));
        }
        holes.push(h as c_int);
    }
    let face_vertices = cage.face_vertex_indices.len();
    let mut fvar = Vec::new();
    if let Some(st) = cage.st {
        fvar.push(channel(st, "st", face_vertices)?);
    }
    if let Some(colors) = cage.colors {
        fvar.push(channel(colors, "colour", face_vertices)?);
    }
    let desc = Descriptor {
        counts: cage
            .face_vertex_counts
            .iter()
            .map(|&c| c as c_int)
            .collect(),
        indices: cage
            .face_vertex_indices
            .iter()
            .map(|&i| i as c_int)
            .collect(),
        crease_pairs,
        crease_weights,
        corners,
        corner_weights,
        holes,
        fvar,
        num_vertices: n as c_int,
        boundary: boundary_code(cage.boundary),
        fvar_interpolation: face_varying_code(cage.face_varying_interpolation),
    };
    Ok((desc, warnings))
}

/// Checks a face-varying channel (`what` its values, for messages) of a cage with
/// `face_vertices` face-vertices and converts it to the shim's form.
fn channel<const N: usize>(
    fv: FaceVarying<N>,
    what: &str,
    face_vertices: usize,
) -> Result<Channel, String> {
    if fv.values.is_empty() || fv.values.len() > (i32::MAX / 4) as usize / N {
        return Err(format!(
            "{} {what} values (1 or more, and fewer)",
            fv.values.len()
        ));
    }
    if fv.indices.len() != face_vertices {
        return Err(format!(
            "{} {what} indices for {face_vertices} face-vertices",
            fv.indices.len()
        ));
    }
    if let Some(&bad) = fv.indices.iter().find(|&&i| i as usize >= fv.values.len()) {
        return Err(format!(
            "{what} index {bad} is out of range: there are {} values",
            fv.values.len()
        ));
    }
    if fv.values.iter().any(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(format!("a {what} value is not finite"));
    }
    Ok(Channel {
        width: N as c_int,
        values: fv.values.as_flattened().to_vec(),
        indices: fv.indices.iter().map(|&i| i as c_int).collect(),
    })
}

impl PatchTable {
    /// Checks the cage, refines it adaptively and builds its patch table and points.
    pub fn build(cage: &Cage) -> Result<PatchTable, String> {
        let (desc, warnings) = describe(cage)?;
        let channels = desc.channels();
        let raw_desc = desc.raw(&channels);
        let mut err = [0 as c_char; 512];
        // SAFETY: every array the descriptor and its channels point to was checked above and
        // outlives the call; `points` holds 3 floats per vertex.
        let raw = unsafe {
            ffi::osd_build(
                &raw_desc,
                cage.points.as_flattened().as_ptr(),
                err.as_mut_ptr(),
                err.len() as c_int,
            )
        };
        let raw = NonNull::new(raw).ok_or_else(|| message(&err))?;
        // SAFETY: `raw` is a valid mesh; the buffers are sized from its own counts.
        let (points, patches) = unsafe {
            let np = ffi::osd_num_points(raw.as_ptr()).max(0) as usize;
            let mut points = vec![[0.0f32; 3]; np];
            ffi::osd_points(raw.as_ptr(), points.as_flattened_mut().as_mut_ptr());
            let count = ffi::osd_num_patches(raw.as_ptr()).max(0);
            let mut patches = Vec::with_capacity(count as usize);
            for i in 0..count {
                let mut p = ffi::OsdPatch::default();
                ffi::osd_get_patch(raw.as_ptr(), i, &mut p);
                patches.push(p);
            }
            (points, patches)
        };
        let mut table = PatchTable {
            raw,
            cage_points: cage.points.len(),
            points,
            patches: Vec::with_capacity(patches.len()),
            warnings,
            st_channel: cage.st.map(|_| 0),
            color_channel: cage.colors.map(|_| c_int::from(cage.st.is_some())),
        };
        for p in patches {
            if p.num_cvs != 16 {
                return Err(format!(
                    "OpenSubdiv made a patch of {} points, not a B-spline patch",
                    p.num_cvs
                ));
            }
            // Points past a boundary may be given as -1: they are extrapolated, never read.
            let np = table.points.len();
            let cvs = p.cvs.map(|i| {
                if i >= 0 && (i as usize) < np {
                    i as u32
                } else {
                    0
                }
            });
            table.patches.push(Patch {
                cvs,
                ptex_face: p.ptex_face as u32,
                u: p.u as u32,
                v: p.v as u32,
                depth: p.depth as u32,
                non_quad_root: p.non_quad_root != 0,
                boundary: p.boundary as u8,
                regular: p.regular != 0,
            });
        }
        Ok(table)
    }

    /// Refined vertices and end-cap points, which [`Patch::cvs`] index.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// The refined vertices and end-cap points, as [`PatchTable::points`] gives them, for
    /// other positions of the same cage: a deforming cage's other motion keys, which keep its
    /// topology, so the same patches index them. `cage` needs one finite point per cage vertex.
    pub fn refine(&self, cage: &[[f32; 3]]) -> Result<Vec<[f32; 3]>, String> {
        if cage.len() != self.cage_points {
            return Err(format!(
                "{} points for a cage of {}",
                cage.len(),
                self.cage_points
            ));
        }
        if let Some(i) = cage.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(format!("point {i} is not finite"));
        }
        let mut out = vec![[0.0f32; 3]; self.points.len()];
        let mut err = [0 as c_char; 512];
        // SAFETY: `cage` holds one point per cage vertex and `out` as many points as the mesh
        // has (`osd_num_points`), 3 floats each; `err` its length.
        let ok = unsafe {
            ffi::osd_refine(
                self.raw.as_ptr(),
                cage.as_flattened().as_ptr(),
                out.as_flattened_mut().as_mut_ptr(),
                err.as_mut_ptr(),
                err.len() as c_int,
            )
        };
        if ok != 0 {
            Ok(out)
        } else {
            Err(message(&err))
        }
    }

    /// The patches, in OpenSubdiv's order.
    pub fn patches(&self) -> &[Patch] {
        &self.patches
    }

    /// What the cage check dropped or flagged.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// OpenSubdiv's own evaluation of patch `i` at ptex coordinates (s, t).
    pub fn eval(&self, i: usize, s: f32, t: f32) -> Option<LimitPoint> {
        if i >= self.patches.len() {
            return None;
        }
        let mut r = LimitPoint {
            p: [0.0; 3],
            ds: [0.0; 3],
            dt: [0.0; 3],
        };
        // SAFETY: `i` is a patch of this table; the outputs hold 3 floats each.
        let ok = unsafe {
            ffi::osd_eval_patch(
                self.raw.as_ptr(),
                i as c_int,
                s,
                t,
                r.p.as_mut_ptr(),
                r.ds.as_mut_ptr(),
                r.dt.as_mut_ptr(),
            )
        };
        (ok != 0).then_some(r)
    }

    /// The texture coordinates of patch `i` at ptex coordinates (s, t), by OpenSubdiv's
    /// face-varying rules; `None` without st.
    pub fn eval_st(&self, i: usize, s: f32, t: f32) -> Option<[f32; 2]> {
        self.eval_face_varying(self.st_channel?, i, s, t)
    }

    /// The vertex colour (RGBA) of patch `i` at ptex coordinates (s, t), by OpenSubdiv's
    /// face-varying rules; `None` without colours.
    pub fn eval_color(&self, i: usize, s: f32, t: f32) -> Option<[f32; 4]> {
        self.eval_face_varying(self.color_channel?, i, s, t)
    }

    /// Face-varying channel `channel` (of `N` floats) of patch `i` at (s, t).
    fn eval_face_varying<const N: usize>(
        &self,
        channel: c_int,
        i: usize,
        s: f32,
        t: f32,
    ) -> Option<[f32; N]> {
        if i >= self.patches.len() {
            return None;
        }
        let mut out = [0.0f32; N];
        // SAFETY: `i` is a patch of this table and `channel` one of its channels, whose
        // values are `N` floats wide (set in `build`): the output holds them.
        let ok = unsafe {
            ffi::osd_eval_fvar(
                self.raw.as_ptr(),
                channel,
                i as c_int,
                s,
                t,
                out.as_mut_ptr(),
            )
        };
        (ok != 0).then_some(out)
    }

    /// The limit point at (s, t) of ptex face `ptex` through OpenSubdiv's limit stencils
    /// (`Far::LimitStencilTableFactory`, which builds its own patches: Gregory end caps).
    pub fn limit_stencil(&self, ptex: u32, s: f32, t: f32) -> Result<LimitPoint, String> {
        let mut r = LimitPoint {
            p: [0.0; 3],
            ds: [0.0; 3],
            dt: [0.0; 3],
        };
        let mut err = [0 as c_char; 512];
        // SAFETY: the outputs hold 3 floats each, `err` its length.
        let ok = unsafe {
            ffi::osd_limit_stencil(
                self.raw.as_ptr(),
                ptex as c_int,
                s,
                t,
                r.p.as_mut_ptr(),
                r.ds.as_mut_ptr(),
                r.dt.as_mut_ptr(),
                err.as_mut_ptr(),
                err.len() as c_int,
            )
        };
        if ok != 0 {
            Ok(r)
        } else {
            Err(message(&err))
        }
    }
}

/// The vertices of uniform Catmull-Clark refinement of `cage` to `level` (1 to 6), as
/// OpenSubdiv computes them: the points the limit surface is approached by.
pub fn uniform_points(cage: &Cage, level: u32) -> Result<Vec<[f32; 3]>, String> {
    if !(1..=6).contains(&level) {
        return Err(format!("level {level} is not 1 to 6"));
    }
    let (desc, _) = describe(cage)?;
    let raw = desc.raw(&[]);
    let mut err = [0 as c_char; 512];
    let call = |out: &mut Vec<[f32; 3]>, err: &mut [c_char; 512]| {
        // SAFETY: the descriptor's arrays were checked; `out` holds `out.len()` points.
        unsafe {
            ffi::osd_uniform_points(
                &raw,
                cage.points.as_flattened().as_ptr(),
                level as c_int,
                out.as_flattened_mut().as_mut_ptr(),
                out.len() as c_int,
                err.as_mut_ptr(),
                err.len() as c_int,
            )
        }
    };
    let mut out = Vec::new();
    let n = call(&mut out, &mut err);
    if n < 0 {
        return Err(message(&err));
    }
    out.resize(n as usize, [0.0; 3]);
    if call(&mut out, &mut err) != n {
        return Err(message(&err));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's cage: 8 corners, 6 quads.
    fn cube(points: &[[f32; 3]]) -> Cage<'_> {
        const FACES: [u32; 24] = [
            0, 1, 3, 2, 2, 3, 7, 6, 6, 7, 5, 4, 4, 5, 1, 0, 1, 5, 7, 3, 4, 0, 2, 6,
        ];
        Cage {
            points,
            face_vertex_counts: &[4; 6],
            face_vertex_indices: &FACES,
            creases: &[],
            corners: &[],
            holes: &[],
            boundary: InterpolateBoundary::EdgeAndCorner,
            face_varying_interpolation: FaceVaryingInterpolation::CornersPlus1,
            st: None,
            colors: None,
        }
    }

    #[test]
    fn refining_moved_points_moves_the_refined_points_alike() {
        let corners: Vec<[f32; 3]> = (0..8)
            .map(|i| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32])
            .collect();
        let table = PatchTable::build(&cube(&corners)).unwrap();
        // The cage's own points give the table's points.
        assert_eq!(table.refine(&corners).unwrap(), table.points());
        // Refinement is affine: a translated and scaled cage refines to the same map of the
        // table's points, and a built table of the moved cage agrees.
        let moved: Vec<[f32; 3]> = corners
            .iter()
            .map(|p| [2.0 * p[0] + 1.0, 2.0 * p[1], 2.0 * p[2] - 3.0])
            .collect();
        let refined = table.refine(&moved).unwrap();
        let rebuilt = PatchTable::build(&cube(&moved)).unwrap();
        assert_eq!(refined.len(), table.points().len());
        for ((r, p), b) in refined.iter().zip(table.points()).zip(rebuilt.points()) {
            let want = [2.0 * p[0] + 1.0, 2.0 * p[1], 2.0 * p[2] - 3.0];
            for c in 0..3 {
                assert!((r[c] - want[c]).abs() < 1e-5 && (r[c] - b[c]).abs() < 1e-5);
            }
        }
        // Another count, or a NaN, is refused.
        assert!(table.refine(&moved[..7]).unwrap_err().contains("7 points"));
        let mut bad = moved.clone();
        bad[3][1] = f32::NAN;
        assert!(table.refine(&bad).unwrap_err().contains("point 3"));
    }
}
