//! Subdivision meshes → bicubic patches, through OpenSubdiv.
//!
//! [`subdivision_primitives`] builds the cage's OpenSubdiv patch table (feature-adaptive
//! refinement to [`reyes_osd::ISOLATION_LEVEL`], B-spline-basis end caps: see `reyes-osd`), so
//! every patch is a bicubic B-spline patch; points past a boundary or an infinitely sharp crease
//! are extrapolated as OpenSubdiv's boundary masks say, and the net is converted to Bezier
//! ([`patch_to_bezier`]). The renderer then splits and dices these patches by exact
//! evaluation, normals from their derivatives.
//!
//! **No cracks.** Adaptive refinement puts patches of different depths side by side (T-junctions)
//! and end caps beside regular patches; their boundary curves agree only up to rounding (or up
//! to the end caps' approximation). So the patch sides are matched *topologically*: every side
//! lies on a line of the cage's parameter space (a cage edge, a spoke of an n-gon from an edge
//! midpoint to the centre, or a line inside a ptex face), covering a dyadic interval of it. On
//! each line the largest intervals get an [`EdgeCurve`] from one of their patches, and every
//! side within such an interval refers to that curve's sub-range. Neighbours therefore place
//! their boundary vertices on the very same polyline (see [`crate::primitives::edge`]).
//!
//! Texture coordinates and vertex colours follow OpenSubdiv's face-varying rules: each is a
//! face-varying channel (colours given per point, per face or per face-vertex become one, as
//! st does), its limit evaluated at each patch's corners (the renderer interpolates them
//! bilinearly across a patch, see [`Attributes::st`] and [`Attributes::color`]).

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3, Vec4};
use reyes_osd::{Cage, FaceVarying, Patch, PatchTable};
use reyes_scene::{Basis, SubdivisionMesh};

use super::shape::KeyedPoints;
use crate::camera::Camera;
use crate::primitives::basis::patch_to_bezier;
use crate::primitives::edge::{EdgeCurve, EdgeRef};
use crate::primitives::{Attributes, BicubicPatch, DiceRate, Primitive};

/// Parameter units of a line: a side's interval is exact in these at any isolation depth.
const UNIT: u32 = 1 << 16;

/// What building one mesh's patches took, for statistics and the benchmark.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SubdivisionStats {
    /// Subdivision meshes converted.
    pub meshes: u64,
    /// Patches OpenSubdiv made.
    pub patches: u64,
    /// Time building topology refiners and patch tables (or refining a kept table's points).
    pub patch_table_time: Duration,
    /// Meshes whose patch table was kept from an earlier frame ([`PatchTables`]).
    pub patch_tables_reused: u64,
}

impl SubdivisionStats {
    /// Adds another mesh's figures.
    pub fn add(&mut self, other: &SubdivisionStats) {
        self.meshes += other.meshes;
        self.patches += other.patches;
        self.patch_table_time += other.patch_table_time;
        self.patch_tables_reused += other.patch_tables_reused;
    }
}

/// What a cage's patch table depends on besides its points: the topology, the tags and the
/// face-varying st and colours (which OpenSubdiv refines into the table). Two meshes with equal keys share
/// one table; their points are refined through it.
#[derive(Debug, Clone, PartialEq)]
struct TopologyKey {
    counts: Vec<u32>,
    indices: Vec<u32>,
    creases: Vec<([u32; 2], f32)>,
    corners: Vec<(u32, f32)>,
    holes: Vec<u32>,
    boundary: reyes_scene::InterpolateBoundary,
    face_varying: reyes_scene::FaceVaryingInterpolation,
    st: Option<Vec<[f32; 2]>>,
    st_indices: Option<Vec<u32>>,
    colors: Option<Vec<Vec4>>,
    color_indices: Option<Vec<u32>>,
}

impl TopologyKey {
    fn of(mesh: &SubdivisionMesh) -> TopologyKey {
        TopologyKey {
            counts: mesh.face_vertex_counts.clone(),
            indices: mesh.face_vertex_indices.clone(),
            creases: mesh.creases.clone(),
            corners: mesh.corners.clone(),
            holes: mesh.holes.clone(),
            boundary: mesh.interpolate_boundary,
            face_varying: mesh.face_varying_interpolation,
            st: mesh.st.clone(),
            st_indices: mesh.st_indices.clone(),
            colors: mesh.colors.clone(),
            color_indices: mesh.color_indices.clone(),
        }
    }

    /// A hash over every field, floats by their bits (equal keys hash alike, as `==` compares
    /// the same bits for the finite values a checked mesh holds).
    fn digest(&self) -> u64 {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.counts.hash(&mut h);
        self.indices.hash(&mut h);
        for (edge, sharpness) in &self.creases {
            (edge, sharpness.to_bits()).hash(&mut h);
        }
        for (vertex, sharpness) in &self.corners {
            (vertex, sharpness.to_bits()).hash(&mut h);
        }
        self.holes.hash(&mut h);
        (self.boundary as u8, self.face_varying as u8).hash(&mut h);
        if let Some(st) = &self.st {
            for v in st {
                v.map(f32::to_bits).hash(&mut h);
            }
        }
        self.st_indices.hash(&mut h);
        if let Some(colors) = &self.colors {
            for v in colors {
                v.to_array().map(f32::to_bits).hash(&mut h);
            }
        }
        self.color_indices.hash(&mut h);
        h.finish()
    }
}

/// A patch table with the cage points it was built from.
struct CachedTable {
    topology: TopologyKey,
    cage: Vec<[f32; 3]>,
    table: PatchTable,
}

/// OpenSubdiv patch tables kept from one frame of a sequence to the next, by topology, so a
/// cage is refined and its patch table built once per sequence, not once per frame; a cage
/// whose points moved is refined through the table it shares ([`PatchTable::refine`], the
/// same arithmetic a new table's points come from, so a frame is bit-identical to one
/// rendered alone).
#[derive(Default)]
pub struct PatchTables {
    tables: HashMap<u64, Vec<CachedTable>>,
}

impl std::fmt::Debug for PatchTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let count: usize = self.tables.values().map(Vec::len).sum();
        write!(f, "PatchTables({count} tables)")
    }
}

impl PatchTables {
    /// The table of `mesh`'s topology (built on first use) and the mesh's own refined points
    /// through it; whether it was reused.
    fn get(
        &mut self,
        mesh: &SubdivisionMesh,
    ) -> Result<(&PatchTable, Vec<[f32; 3]>, bool), String> {
        let topology = TopologyKey::of(mesh);
        let cage: Vec<[f32; 3]> = mesh.points.iter().map(|p| p.to_array()).collect();
        let bucket = self.tables.entry(topology.digest()).or_default();
        let found = bucket.iter().position(|c| c.topology == topology);
        let reused = found.is_some();
        let index = match found {
            Some(i) => i,
            None => {
                bucket.push(CachedTable {
                    table: patch_table(mesh)?,
                    topology,
                    cage: cage.clone(),
                });
                bucket.len() - 1
            }
        };
        let cached = &bucket[index];
        let points = if cached.cage == cage {
            cached.table.points().to_vec()
        } else {
            cached.table.refine(&cage)?
        };
        Ok((&cached.table, points, reused))
    }
}

/// A line of the cage's parameter space that patch sides lie on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Line {
    /// The cage edge between two vertices (lower index first), parameter from the lower one.
    Edge(u32, u32),
    /// In face `0`, the segment from the midpoint of its edge `1` (vertex 1 to 1 + 1) to the
    /// face's centre.
    Spoke(u32, u32),
    /// Inside ptex face `0`: the line of constant v (`true`) or u (`false`) at coordinate `2`.
    Inner(u32, bool, u32),
}

/// Where a patch side lies: its line and the interval `[lo, hi]` of it, and whether the side
/// runs from `hi` to `lo`.
#[derive(Debug, Clone, Copy)]
struct Place {
    line: Line,
    lo: u32,
    hi: u32,
    reversed: bool,
}

/// The base face and sub-face (for n-gons) of every ptex face, in OpenSubdiv's ptex order.
struct Ptex {
    /// (base face, sub-face or `None` for a quad, first face-vertex of the base face).
    faces: Vec<(u32, Option<u32>, usize)>,
}

impl Ptex {
    fn new(counts: &[u32]) -> Ptex {
        let mut faces = Vec::new();
        let mut start = 0usize;
        for (f, &c) in counts.iter().enumerate() {
            if c == 4 {
                faces.push((f as u32, None, start));
            } else {
                faces.extend((0..c).map(|k| (f as u32, Some(k), start)));
            }
            start += c as usize;
        }
        Ptex { faces }
    }
}

/// The line under ptex face `ptex`'s side `side` (0: v = 0, 1: u = 1, 2: v = 1, 3: u = 0) and
/// the affine map from the side's coordinate x (along u for sides 0 and 2, along v for 1 and 3,
/// in [`UNIT`]s) to the line's parameter.
fn ptex_side(mesh: &SubdivisionMesh, ptex: &Ptex, face: usize, side: usize, x: u32) -> (Line, u32) {
    let (f, sub, start) = ptex.faces[face];
    let count = mesh.face_vertex_counts[f as usize] as usize;
    let vert = |k: usize| mesh.face_vertex_indices[start + k % count];
    // Along the cage edge from vertex a (x = 0) to b, covering the fraction `1 / div` of it.
    let edge = |a: u32, b: u32, div: u32| {
        let t = x / div;
        if a < b {
            (Line::Edge(a, b), t)
        } else {
            (Line::Edge(b, a), UNIT - t)
        }
    };
    match sub {
        None => match side {
            0 => edge(vert(0), vert(1), 1),
            1 => edge(vert(1), vert(2), 1),
            2 => edge(vert(3), vert(2), 1),
            _ => edge(vert(0), vert(3), 1),
        },
        Some(k) => {
            let k = k as usize;
            match side {
                0 => edge(vert(k), vert(k + 1), 2),
                3 => edge(vert(k), vert(k + count - 1), 2),
                1 => (Line::Spoke(f, k as u32), x),
                _ => (Line::Spoke(f, ((k + count - 1) % count) as u32), x),
            }
        }
    }
}

/// The places of a patch's four sides.
fn side_places(mesh: &SubdivisionMesh, ptex: &Ptex, patch: &Patch) -> [Place; 4] {
    let [s0, s1, t0, t1] = patch.domain().map(|x| (x * UNIT as f32) as u32);
    let face = patch.ptex_face as usize;
    // (constant coordinate, along-u?, from, to) per side.
    let sides = [
        (t0, true, s0, s1),
        (s1, false, t0, t1),
        (t1, true, s0, s1),
        (s0, false, t0, t1),
    ];
    std::array::from_fn(|k| {
        let (c, along_u, a, b) = sides[k];
        let (line, la, lb) = if c == 0 || c == UNIT {
            let ptex_side_index = match (along_u, c == 0) {
                (true, true) => 0,
                (false, false) => 1,
                (true, false) => 2,
                (false, true) => 3,
            };
            let (line, la) = ptex_side(mesh, ptex, face, ptex_side_index, a);
            let (_, lb) = ptex_side(mesh, ptex, face, ptex_side_index, b);
            (line, la, lb)
        } else {
            (Line::Inner(patch.ptex_face, along_u, c), a, b)
        };
        Place {
            line,
            lo: la.min(lb),
            hi: la.max(lb),
            reversed: la > lb,
        }
    })
}

/// The patch's B-spline net with the points past masked sides extrapolated.
fn bspline_net(points: &[[f32; 3]], patch: &Patch) -> [Vec3; 16] {
    let mut n: [Vec3; 16] = patch.cvs.map(|i| Vec3::from_array(points[i as usize]));
    let m = patch.boundary;
    for j in 0..4 {
        if m & 8 != 0 {
            n[4 * j] = 2.0 * n[4 * j + 1] - n[4 * j + 2];
        }
        if m & 2 != 0 {
            n[4 * j + 3] = 2.0 * n[4 * j + 2] - n[4 * j + 1];
        }
    }
    for i in 0..4 {
        if m & 1 != 0 {
            n[i] = 2.0 * n[4 + i] - n[8 + i];
        }
        if m & 4 != 0 {
            n[12 + i] = 2.0 * n[8 + i] - n[4 + i];
        }
    }
    n
}

/// The Bezier net of `patch` (object space).
pub fn bezier_net(points: &[[f32; 3]], patch: &Patch) -> [Vec3; 16] {
    patch_to_bezier(&bspline_net(points, patch), Basis::BSpline, Basis::BSpline)
}

/// The cage as OpenSubdiv takes it, with its face-varying st and colours.
fn cage<'a>(
    mesh: &'a SubdivisionMesh,
    points: &'a [[f32; 3]],
    st: Option<&'a FaceVaryingTable<[f32; 2]>>,
    colors: Option<&'a FaceVaryingTable<[f32; 4]>>,
) -> Cage<'a> {
    Cage {
        points,
        face_vertex_counts: &mesh.face_vertex_counts,
        face_vertex_indices: &mesh.face_vertex_indices,
        creases: &mesh.creases,
        corners: &mesh.corners,
        holes: &mesh.holes,
        boundary: mesh.interpolate_boundary,
        face_varying_interpolation: mesh.face_varying_interpolation,
        st: st.map(|(values, indices)| FaceVarying { values, indices }),
        colors: colors.map(|(values, indices)| FaceVarying { values, indices }),
    }
}

/// A face-varying channel: the values and one index into them per face-vertex.
type FaceVaryingTable<T> = (Vec<T>, Vec<u32>);

/// The face-varying table of a channel of `mesh` (`what`, for messages): `values` indexed by
/// `indices`, or one per point or per face-vertex made face-varying.
fn face_varying<T: Clone>(
    mesh: &SubdivisionMesh,
    values: Option<&Vec<T>>,
    indices: Option<&Vec<u32>>,
    what: &str,
) -> Result<Option<FaceVaryingTable<T>>, String> {
    let Some(values) = values else {
        return Ok(None);
    };
    let indices = match indices {
        Some(ix) => ix.clone(),
        None if values.len() == mesh.points.len() => mesh.face_vertex_indices.clone(),
        None if values.len() == mesh.face_vertex_indices.len() => {
            (0..values.len() as u32).collect()
        }
        None => {
            return Err(format!(
                "{} {what} values: neither one per point ({}) nor one per face-vertex ({})",
                values.len(),
                mesh.points.len(),
                mesh.face_vertex_indices.len()
            ))
        }
    };
    Ok(Some((values.clone(), indices)))
}

/// Builds the OpenSubdiv patch table of `mesh` (object space).
pub fn patch_table(mesh: &SubdivisionMesh) -> Result<PatchTable, String> {
    let points: Vec<[f32; 3]> = mesh.points.iter().map(|p| p.to_array()).collect();
    let st = face_varying(mesh, mesh.st.as_ref(), mesh.st_indices.as_ref(), "st")?;
    let rgba: Option<Vec<[f32; 4]>> = mesh
        .colors
        .as_ref()
        .map(|c| c.iter().map(|c| c.to_array()).collect());
    let colors = face_varying(mesh, rgba.as_ref(), mesh.color_indices.as_ref(), "colour")?;
    PatchTable::build(&cage(mesh, &points, st.as_ref(), colors.as_ref()))
}

/// Appends the camera-space bicubic patches of `mesh` to `out`, with shared edges; returns the
/// figures and OpenSubdiv's warnings about the cage. `shape` holds the cage's points at each
/// motion key: one patch table serves the topology (from `tables`, built there on first use),
/// the mesh's own points and a deforming cage's other keys are refined through it
/// ([`PatchTable::refine`]), so every key has the same patches and every patch a net per key.
#[allow(clippy::too_many_arguments)]
pub(super) fn subdivision_primitives(
    mesh: &SubdivisionMesh,
    shape: &KeyedPoints<Vec3>,
    flip: bool,
    object: u32,
    camera: &Camera,
    rate: DiceRate,
    tables: &mut PatchTables,
    out: &mut Vec<Primitive>,
) -> Result<(SubdivisionStats, Vec<String>), String> {
    let start = Instant::now();
    let (table, own_points, reused) = tables.get(mesh)?;
    let stats = SubdivisionStats {
        meshes: 1,
        patches: table.patches().len() as u64,
        patch_table_time: start.elapsed(),
        patch_tables_reused: u64::from(reused),
    };
    let refined = shape.derive(&own_points, |cage| {
        let cage: Vec<[f32; 3]> = cage.iter().map(|p| p.to_array()).collect();
        table.refine(&cage)
    })?;
    let ptex = Ptex::new(&mesh.face_vertex_counts);
    let has_st = mesh.st.is_some();
    let has_colors = mesh.colors.is_some();
    let first = out.len();
    let mut places = Vec::with_capacity(table.patches().len());
    let mut nets: Vec<Vec<[Vec3; 16]>> = Vec::with_capacity(table.patches().len());
    let mut attrs = Vec::with_capacity(table.patches().len());
    for (i, patch) in table.patches().iter().enumerate() {
        if patch.ptex_face as usize >= ptex.faces.len() {
            return Err(format!("OpenSubdiv named ptex face {}", patch.ptex_face));
        }
        let keys = refined.per_key(|points| bezier_net(points, patch));
        if !keys.as_flattened().iter().all(|p| p.is_finite()) {
            return Err("a patch has non-finite control points".into());
        }
        nets.push(keys);
        let [s0, s1, t0, t1] = patch.domain();
        let corners = [(s0, t0), (s1, t0), (s0, t1), (s1, t1)];
        let st = corners.map(|(s, t)| {
            has_st
                .then(|| table.eval_st(i, s, t))
                .flatten()
                .map_or(Vec2::new(s, t), Vec2::from_array)
        });
        let mut attr = Attributes::new(object, [s0, s1, t0, t1], st, flip);
        if has_colors {
            let color: Option<Vec<Vec4>> = corners
                .iter()
                .map(|&(s, t)| table.eval_color(i, s, t).map(Vec4::from_array))
                .collect();
            attr.color = color.map(|c| [c[0], c[1], c[2], c[3]]);
        }
        attrs.push(attr);
        places.push(side_places(mesh, &ptex, patch));
    }
    let edges = shared_edges(&places, &nets, camera, rate);
    for ((keys, attr), edges) in nets.into_iter().zip(attrs).zip(edges) {
        out.push(Primitive::Bicubic(BicubicPatch { keys, edges, attr }));
    }
    debug_assert_eq!(out.len() - first, table.patches().len());
    Ok((stats, table.warnings().to_vec()))
}

/// Control points of side `side` of a Bezier net, in the side's direction.
fn side_points(net: &[Vec3; 16], side: usize) -> [Vec3; 4] {
    match side {
        0 => [net[0], net[1], net[2], net[3]],
        1 => [net[3], net[7], net[11], net[15]],
        2 => [net[12], net[13], net[14], net[15]],
        _ => [net[0], net[4], net[8], net[12]],
    }
}

/// The four shared edges of every patch: on each line, the largest intervals own a curve and
/// every side within one refers to its sub-range.
fn shared_edges(
    places: &[[Place; 4]],
    nets: &[Vec<[Vec3; 16]>],
    camera: &Camera,
    rate: DiceRate,
) -> Vec<[EdgeRef; 4]> {
    let mut lines: HashMap<Line, Vec<(usize, usize)>> = HashMap::new();
    for (p, sides) in places.iter().enumerate() {
        for (s, place) in sides.iter().enumerate() {
            lines.entry(place.line).or_default().push((p, s));
        }
    }
    let mut refs: Vec<[Option<EdgeRef>; 4]> = vec![Default::default(); places.len()];
    for (_, mut sides) in lines {
        // Longest first at each start: dyadic intervals nest, so a sweep finds the owners.
        sides.sort_by_key(|&(p, s)| {
            let pl = places[p][s];
            (pl.lo, std::cmp::Reverse(pl.hi), p, s)
        });
        let mut owner: Option<(Place, EdgeRef)> = None;
        for (p, s) in sides {
            let pl = places[p][s];
            let inside = owner.as_ref().is_some_and(|(o, _)| pl.hi <= o.hi);
            if !inside {
                let keys = nets[p].iter().map(|n| side_points(n, s)).collect();
                let r = EdgeCurve::shared(3, keys, camera, rate);
                owner = Some((pl, r.clone()));
                refs[p][s] = Some(r);
                continue;
            }
            let (o, oref) = owner.as_ref().expect("inside an owner");
            // Line parameter → the owner side's parameter.
            let len = (o.hi - o.lo) as f32;
            let q = |l: u32| {
                let f = (l - o.lo) as f32 / len;
                if o.reversed {
                    1.0 - f
                } else {
                    f
                }
            };
            let (from, to) = if pl.reversed {
                (pl.hi, pl.lo)
            } else {
                (pl.lo, pl.hi)
            };
            refs[p][s] = Some(oref.sub(q(from), q(to)));
        }
    }
    refs.into_iter()
        .map(|r| r.map(|e| e.expect("every side is on a line")))
        .collect()
}
