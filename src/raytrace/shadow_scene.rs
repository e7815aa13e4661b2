//! The shadow triangles in an Embree 3 scene (the `embree` crate's raw `sys` bindings; the
//! crate's safe wrappers borrow their device, which a scene kept for a frame cannot).
//!
//! Two geometries: the opaque triangles, whose first hit ends a shadow ray inside Embree, and
//! the see-through ones (opacity below 1, texture alpha, cut-outs), whose every hit goes to an
//! occlusion filter that asks the caller whether the ray goes on. The scene is built at
//! medium quality (a binned SAH, no spatial splits), so each triangle sits in one leaf and the
//! filter sees each crossed triangle once (a high-quality build may report a hit twice, which
//! would count a transparent surface's opacity twice), and in robust mode, whose watertight
//! triangle test lets no ray slip through the seam between two triangles. Embree reads the
//! triangles' vertex and index arrays in place (shared buffers, kept by the scene), so they are
//! not copied; the compact scene flag, whose leaves would index those vertices instead of
//! holding each triangle's corners, is not set: it saved a quarter of the scene's bytes but
//! traced shadow rays in 29 to 42 % more instructions. Queries are thread-safe on the committed
//! scene; each carries its own callback in its context.

use std::ffi::{c_void, CString};
use std::sync::atomic::{AtomicIsize, Ordering};

use ::embree::sys::{
    rtcAttachGeometry, rtcCommitGeometry, rtcCommitScene, rtcGetDeviceError, rtcGetDeviceProperty,
    rtcNewDevice, rtcNewGeometry, rtcNewScene, rtcOccluded1, rtcOccluded8, rtcReleaseDevice,
    rtcReleaseGeometry, rtcReleaseScene, rtcSetDeviceMemoryMonitorFunction,
    rtcSetGeometryOccludedFilterFunction, rtcSetSceneBuildQuality, rtcSetSceneFlags,
    rtcSetSharedGeometryBuffer, RTCBufferType, RTCBuildQuality, RTCDevice, RTCDeviceProperty,
    RTCError, RTCFilterFunctionNArguments, RTCFormat, RTCGeometryType, RTCIntersectContext,
    RTCIntersectContextFlags, RTCRay, RTCRay8, RTCScene, RTCSceneFlags,
};
use glam::Vec3;

/// Embree could not make the scene (an unsupported CPU, or out of memory).
#[derive(Debug, thiserror::Error)]
#[error("Embree could not build the shadow scene: {0}")]
pub struct EmbreeError(String);

/// The id kept for a kind of triangle the scene has none of.
const NO_GEOMETRY: u32 = u32::MAX;

/// Triangles with shared corners, as Embree reads them in place (no copy): corner positions
/// and three indices into them per triangle. A diced grid's triangles share its vertices (up to
/// six triangles a vertex), so a curved patch's take about half the bytes of three corners per
/// triangle.
#[derive(Debug, Default)]
pub struct Mesh {
    /// Corner positions.
    pub vertices: Vec<[f32; 3]>,
    /// Per triangle, its corners' indices into `vertices`.
    pub indices: Vec<[u32; 3]>,
}

impl Mesh {
    /// Each triangle's corners.
    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.indices
            .iter()
            .map(|t| t.map(|i| Vec3::from_array(self.vertices[i as usize])))
    }

    /// Adds `other`'s triangles after this mesh's.
    pub fn append(&mut self, other: Mesh) {
        let first = self.vertices.len() as u32;
        self.vertices.extend(other.vertices);
        self.indices
            .extend(other.indices.iter().map(|t| t.map(|i| first + i)));
    }

    /// Bytes of its two arrays.
    fn bytes(&self) -> usize {
        std::mem::size_of_val(&self.vertices[..]) + std::mem::size_of_val(&self.indices[..])
    }
}

/// A committed Embree scene of shadow triangles, with its own device.
pub struct ShadowScene {
    device: RTCDevice,
    scene: RTCScene,
    /// The opaque and the see-through triangles, which Embree reads in place: kept until the
    /// scene is released.
    meshes: [Mesh; 2],
    /// The see-through triangles' geometry id ([`NO_GEOMETRY`] when there are none).
    see_through: u32,
    /// Bytes Embree holds for this device (its memory monitor's running total), boxed so the
    /// monitor's pointer to it stays put.
    allocated: Box<AtomicIsize>,
    /// Whether the library traces eight-wide packets natively (one built without ray packets
    /// refuses `rtcOccluded8`, and without native support it is only emulated, with no promise
    /// that callbacks keep the packet's order): without them a packet's rays are traced one by
    /// one.
    packets: bool,
}

// SAFETY: a committed Embree scene is immutable and Embree's ray queries on it are thread-safe;
// the device and scene are released only in `drop`, which takes the scene by value.
unsafe impl Send for ShadowScene {}
// SAFETY: as above: `&self` only issues ray queries.
unsafe impl Sync for ShadowScene {}

impl std::fmt::Debug for ShadowScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShadowScene")
            .field("bytes", &self.bytes())
            .finish_non_exhaustive()
    }
}

/// Rays traced together by [`ShadowScene::occluded_packet`]: Embree's eight-wide packets.
pub const PACKET: usize = 8;

/// What the see-through filter hands back for a hit: the query's ray (its lane in a packet, 0
/// for a single ray), the triangle's index and the hit's barycentric weights; it returns
/// whether the ray gets through.
pub type SeeThrough<'a> = &'a mut dyn FnMut(usize, u32, Vec3) -> bool;

/// A ray query's context: Embree's, then the callback the occlusion filter calls (Embree hands
/// the filter the context pointer the query was given, so it can be cast back).
#[repr(C)]
struct Query<'a> {
    base: RTCIntersectContext,
    on_see_through: SeeThrough<'a>,
}

impl<'a> Query<'a> {
    /// A query of rays Embree may take as `flags` says (coherent or not) calling
    /// `on_see_through` for see-through hits.
    fn new(flags: RTCIntersectContextFlags, on_see_through: SeeThrough<'a>) -> Query<'a> {
        Query {
            base: RTCIntersectContext {
                flags,
                filter: None,
                instID: [u32::MAX; 1],
            },
            on_see_through,
        }
    }
}

/// A packet's valid mask, aligned as Embree reads it (32 bytes for eight lanes).
#[repr(C, align(32))]
struct Valid([i32; PACKET]);

/// Whether a segment is one Embree can trace: an empty or undefined segment crosses nothing
/// (Embree leaves such a ray's far end as it was, which could read as blocked).
fn traceable(origin: Vec3, dir: Vec3, t_max: f32) -> bool {
    t_max > 0.0 && origin.is_finite() && dir.is_finite()
}

/// Counts the device's allocations into the `AtomicIsize` behind `user` (Embree calls it from
/// any of its threads, with negative `bytes` for frees); never refuses one.
unsafe extern "C" fn monitor(
    user: *mut c_void,
    bytes: ::embree::sys::ssize_t,
    _post: bool,
) -> bool {
    // SAFETY: `user` is the `allocated` box of the ShadowScene owning the device, which
    // outlives it.
    let allocated = unsafe { &*(user as *const AtomicIsize) };
    allocated.fetch_add(bytes, Ordering::Relaxed);
    true
}

/// The see-through geometry's occlusion filter: hands each hit (the ray's lane in its query,
/// triangle index, barycentric weights of its corners) to the query's callback and rejects the
/// hit, so traversal goes on, when the callback says the ray gets through. Embree may call it
/// with fewer rays than the query traced, so a ray's lane is read from its `id`, which the
/// query set to it.
unsafe extern "C" fn filter_see_through(args: *const RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for `N` rays; the context is the `Query` that
    // `ShadowScene::occluded` or `occluded_packet` made for this query.
    unsafe {
        let args = &*args;
        let query = &mut *(args.context as *mut Query);
        let n = args.N as usize;
        let hit = args.hit as *const f32;
        // RTCRayN is a structure of arrays too: org, tnear, dir, time, tfar, mask, id, flags.
        let ids = (args.ray as *const u32).add(10 * n);
        for i in 0..n {
            let valid = args.valid.add(i);
            if *valid == 0 {
                continue;
            }
            // RTCHitN is a structure of arrays: Ng x, y, z, u, v, primID, geomID, ...
            let u = *hit.add(3 * n + i);
            let v = *hit.add(4 * n + i);
            let prim = *(hit.add(5 * n + i) as *const u32);
            let lane = *ids.add(i) as usize;
            if (query.on_see_through)(lane, prim, Vec3::new(1.0 - u - v, u, v)) {
                *valid = 0;
            }
        }
    }
}

impl ShadowScene {
    /// Builds the scene over `opaque` and `see_through` triangles on `threads` threads; the
    /// scene keeps the meshes, which Embree reads in place.
    pub fn build(
        opaque: Mesh,
        see_through: Mesh,
        threads: usize,
    ) -> Result<ShadowScene, EmbreeError> {
        // Embree reads every index's vertex unchecked: a mesh made wrong is refused here.
        for mesh in [&opaque, &see_through] {
            let n = mesh.vertices.len();
            if mesh.indices.iter().flatten().any(|&i| i as usize >= n) {
                return Err(EmbreeError(format!(
                    "a triangle indexes past its mesh's {n} vertices"
                )));
            }
        }
        let config = CString::new(format!("threads={}", threads.max(1))).expect("no NUL");
        // SAFETY: plain Embree calls on handles made here; every buffer is written within the
        // size it was made with; errors are checked before the scene is used.
        unsafe {
            let device = rtcNewDevice(config.as_ptr());
            if device.is_null() {
                return Err(EmbreeError("no device (is the CPU supported?)".into()));
            }
            let allocated = Box::new(AtomicIsize::new(0));
            rtcSetDeviceMemoryMonitorFunction(
                device,
                Some(monitor),
                &*allocated as *const AtomicIsize as *mut c_void,
            );
            let scene = rtcNewScene(device);
            let mut shadows = ShadowScene {
                device,
                scene,
                meshes: [opaque, see_through].map(padded),
                see_through: NO_GEOMETRY,
                allocated,
                packets: rtcGetDeviceProperty(device, RTCDeviceProperty::NATIVE_RAY8_SUPPORTED)
                    != 0,
            };
            if scene.is_null() {
                return Err(shadows.error("no scene"));
            }
            rtcSetSceneBuildQuality(scene, RTCBuildQuality::MEDIUM);
            rtcSetSceneFlags(scene, RTCSceneFlags::ROBUST);
            shadows.attach(0, false)?;
            shadows.see_through = shadows.attach(1, true)?;
            rtcCommitScene(scene);
            // (Reading the error clears it: its code is kept from this one read.)
            match rtcGetDeviceError(device) {
                RTCError::NONE => Ok(shadows),
                code => Err(EmbreeError(format!("commit ({code:?})"))),
            }
        }
    }

    /// Attaches mesh `which` of `self.meshes` as one geometry (with the see-through filter
    /// when `filtered`) and returns its id, or [`NO_GEOMETRY`] when it has no triangles.
    unsafe fn attach(&mut self, which: usize, filtered: bool) -> Result<u32, EmbreeError> {
        let mesh = &self.meshes[which];
        if mesh.indices.is_empty() {
            return Ok(NO_GEOMETRY);
        }
        // SAFETY: the buffers are the mesh's own arrays, which the scene keeps unchanged until
        // it is released; the counts leave out the padding `padded` added, which Embree's
        // 16-byte loads of the last vertex and the last index triple read.
        unsafe {
            let geometry = rtcNewGeometry(self.device, RTCGeometryType::TRIANGLE);
            if geometry.is_null() {
                return Err(self.error("no geometry"));
            }
            rtcSetSharedGeometryBuffer(
                geometry,
                RTCBufferType::VERTEX,
                0,
                RTCFormat::FLOAT3,
                mesh.vertices.as_ptr() as *const c_void,
                0,
                12,
                mesh.vertices.len() - 1,
            );
            rtcSetSharedGeometryBuffer(
                geometry,
                RTCBufferType::INDEX,
                0,
                RTCFormat::UINT3,
                mesh.indices.as_ptr() as *const c_void,
                0,
                12,
                mesh.indices.len() - 1,
            );
            if filtered {
                rtcSetGeometryOccludedFilterFunction(geometry, Some(filter_see_through));
            }
            rtcCommitGeometry(geometry);
            let id = rtcAttachGeometry(self.scene, geometry);
            // The scene holds its own reference.
            rtcReleaseGeometry(geometry);
            match rtcGetDeviceError(self.device) {
                RTCError::NONE => Ok(id),
                code => Err(EmbreeError(format!("geometry ({code:?})"))),
            }
        }
    }

    /// The device's last error, as an [`EmbreeError`] saying what step failed.
    fn error(&self, step: &str) -> EmbreeError {
        // SAFETY: the device is live.
        let code = unsafe { rtcGetDeviceError(self.device) };
        EmbreeError(format!("{step} ({code:?})"))
    }

    /// Bytes held for the scene: Embree's hierarchy and the triangle meshes it reads.
    pub fn bytes(&self) -> usize {
        self.allocated.load(Ordering::Relaxed).max(0) as usize
            + self.meshes.iter().map(Mesh::bytes).sum::<usize>()
    }

    /// Whether the segment from `origin` to `origin + dir · t_max` is blocked: by an opaque
    /// triangle, or by a see-through one for which `on_see_through(index, barycentric)`
    /// returns `false` (it returns `true` when the ray gets through that hit; it is called
    /// once per see-through triangle crossed, in no particular order, until it says `false`).
    #[inline]
    pub fn occluded(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        on_see_through: SeeThrough,
    ) -> bool {
        if !traceable(origin, dir, t_max) {
            return false;
        }
        let mut once = told_once(on_see_through);
        let mut query = Query::new(RTCIntersectContextFlags::INCOHERENT, &mut once);
        let mut ray = RTCRay {
            org_x: origin.x,
            org_y: origin.y,
            org_z: origin.z,
            tnear: 0.0,
            dir_x: dir.x,
            dir_y: dir.y,
            dir_z: dir.z,
            time: 0.0,
            tfar: t_max,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        };
        // SAFETY: the scene is committed; `query` starts with Embree's context, as the filter
        // expects, and lives until the call returns.
        unsafe { rtcOccluded1(self.scene, &mut query.base, &mut ray) };
        // Embree marks a blocked ray by setting its far end to −∞.
        ray.tfar == f32::NEG_INFINITY
    }

    /// [`ShadowScene::occluded`] for up to [`PACKET`] segments `(origin, dir, t_max)` at once,
    /// traced as one packet: rays that start close together and head the same way (a grid's
    /// towards one light) share their traversal. Lane `k` of the answer is segment `k`'s;
    /// `on_see_through` is told each hit's lane.
    pub fn occluded_packet(
        &self,
        rays: &[(Vec3, Vec3, f32)],
        on_see_through: SeeThrough,
    ) -> [bool; PACKET] {
        debug_assert!(rays.len() <= PACKET, "{} rays for one packet", rays.len());
        if !self.packets {
            return std::array::from_fn(|k| {
                rays.get(k).is_some_and(|&(origin, dir, t_max)| {
                    self.occluded(origin, dir, t_max, &mut |_, i, bary| {
                        on_see_through(k, i, bary)
                    })
                })
            });
        }
        let mut valid = Valid([0; PACKET]);
        let mut packet = RTCRay8 {
            org_x: [0.0; PACKET],
            org_y: [0.0; PACKET],
            org_z: [0.0; PACKET],
            tnear: [0.0; PACKET],
            dir_x: [0.0; PACKET],
            dir_y: [0.0; PACKET],
            dir_z: [1.0; PACKET],
            time: [0.0; PACKET],
            tfar: [0.0; PACKET],
            mask: [u32::MAX; PACKET],
            id: std::array::from_fn(|k| k as u32),
            flags: [0; PACKET],
        };
        for (k, &(origin, dir, t_max)) in rays.iter().enumerate().take(PACKET) {
            if !traceable(origin, dir, t_max) {
                continue;
            }
            valid.0[k] = -1;
            [packet.org_x[k], packet.org_y[k], packet.org_z[k]] = origin.to_array();
            [packet.dir_x[k], packet.dir_y[k], packet.dir_z[k]] = dir.to_array();
            packet.tfar[k] = t_max;
        }
        if valid.0.iter().all(|&v| v == 0) {
            return [false; PACKET];
        }
        let mut once = told_once(on_see_through);
        let mut query = Query::new(RTCIntersectContextFlags::COHERENT, &mut once);
        // SAFETY: as for `occluded`; the valid mask and the packet are aligned as Embree
        // asks (32 bytes) and live until the call returns.
        unsafe { rtcOccluded8(valid.0.as_ptr(), self.scene, &mut query.base, &mut packet) };
        std::array::from_fn(|k| valid.0[k] != 0 && packet.tfar[k] == f32::NEG_INFINITY)
    }
}

/// `on_see_through` told each see-through triangle at most once per ray. Embree's packet
/// traversal may report a hit it rejected again (one ray in seven through a glass box, in
/// `shadow_scene::tests`), and a ray's transmission is the product over the triangles it
/// crosses, each once; a repeat is let through, as its first report was or the ray has ended.
fn told_once(on_see_through: SeeThrough<'_>) -> impl FnMut(usize, u32, Vec3) -> bool + '_ {
    // Per lane, so a packet's lanes do not scan one another's crossings.
    let mut told: [Vec<u32>; PACKET] = Default::default();
    move |lane, i, bary| {
        let told = &mut told[lane % PACKET];
        if told.contains(&i) {
            return true;
        }
        told.push(i);
        on_see_through(lane, i, bary)
    }
}

/// `mesh` with one more vertex and one more index triple at the end (Embree 3 asks that the
/// last element of a shared buffer be readable 16 bytes on: it reads them with 16-byte loads).
fn padded(mut mesh: Mesh) -> Mesh {
    if !mesh.indices.is_empty() {
        mesh.vertices.push([0.0; 3]);
        mesh.indices.push([0; 3]);
    }
    mesh
}

impl Drop for ShadowScene {
    fn drop(&mut self) {
        // SAFETY: the handles were made in `build` and are released once, the scene first.
        unsafe {
            rtcReleaseScene(self.scene);
            rtcReleaseDevice(self.device);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `triangles` as a mesh, each with its own three corners.
    fn mesh(triangles: &[[Vec3; 3]]) -> Mesh {
        Mesh {
            vertices: triangles.iter().flatten().map(|p| p.to_array()).collect(),
            indices: (0..triangles.len() as u32)
                .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
                .collect(),
        }
    }

    /// A grid of small triangles in the plane z = `z`, `n` × `n` over [0, 1]².
    fn sheet(n: usize, z: f32) -> Vec<[Vec3; 3]> {
        let mut t = Vec::new();
        let s = 1.0 / n as f32;
        for j in 0..n {
            for i in 0..n {
                let p = |a: usize, b: usize| Vec3::new(a as f32 * s, b as f32 * s, z);
                t.push([p(i, j), p(i + 1, j), p(i, j + 1)]);
                t.push([p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
        t
    }

    #[test]
    fn a_mesh_indexing_past_its_vertices_is_refused() {
        let bad = Mesh {
            vertices: vec![[0.0; 3]; 3],
            indices: vec![[0, 1, 3]],
        };
        let Err(err) = ShadowScene::build(bad, Mesh::default(), 1) else {
            panic!("a bad index was accepted");
        };
        assert!(err.to_string().contains("3 vertices"), "{err}");
    }

    #[test]
    fn rays_through_a_shared_edge_never_slip_through() {
        // Two triangles sharing the diagonal of a quad; rays aimed exactly at the diagonal.
        let (p00, p10, p01, p11) = (
            Vec3::new(-1.0, -1.0, 3.0),
            Vec3::new(1.0, -1.0, 3.3),
            Vec3::new(-1.0, 1.0, 2.7),
            Vec3::new(1.0, 1.0, 3.0),
        );
        let quad = mesh(&[[p00, p10, p01], [p10, p11, p01]]);
        let scene = ShadowScene::build(quad, Mesh::default(), 1).unwrap();
        let origin = Vec3::new(0.01, -0.02, 0.0);
        for i in 0..=200 {
            let target = p10.lerp(p01, i as f32 / 200.0);
            let blocked = scene.occluded(origin, target - origin, 2.0, &mut |_, _, _| true);
            assert!(blocked, "ray {i} slipped through the shared edge");
        }
        // Rays stopping short of the quad, or passing beside it, are not blocked, nor are
        // empty or undefined segments.
        assert!(!scene.occluded(origin, Vec3::Z, 2.5, &mut |_, _, _| true));
        for t_max in [0.0, -1.0, f32::NAN] {
            assert!(!scene.occluded(origin, Vec3::Z, t_max, &mut |_, _, _| true));
        }
        assert!(!scene.occluded(Vec3::NAN, Vec3::Z, 10.0, &mut |_, _, _| true));
        assert!(!scene.occluded(Vec3::new(5.0, 0.0, 0.0), Vec3::Z, 10.0, &mut |_, _, _| true));
    }

    #[test]
    fn see_through_hits_are_each_reported_once_with_their_corners_weights() {
        // Two see-through sheets (800 and 338 triangles) and an opaque one behind them.
        let mut glass = sheet(20, 1.0);
        let front = glass.len() as u32;
        glass.extend(sheet(13, 2.0));
        let scene = ShadowScene::build(mesh(&sheet(5, 3.0)), mesh(&glass), 2).unwrap();
        assert!(scene.bytes() > glass.len() * 48, "{} bytes", scene.bytes());
        for k in 0..300 {
            let x = 0.02 + 0.96 * (k as f32 * 0.618_034).fract();
            let y = 0.02 + 0.96 * (k as f32 * 0.414_213_5).fract();
            let origin = Vec3::new(x, y, 0.0);
            let mut hits = Vec::new();
            let mut record = |_, i: u32, bary: Vec3| {
                let [a, b, c] = glass[i as usize];
                hits.push((i < front, a * bary.x + b * bary.y + c * bary.z));
                true
            };
            // Up to between the glass and the opaque sheet: through both panes, not blocked.
            assert!(!scene.occluded(origin, Vec3::Z, 2.5, &mut record));
            hits.sort_by_key(|h| !h.0);
            assert_eq!(hits.len(), 2, "ray {k}: {hits:?}");
            assert!(hits[0].0 && !hits[1].0, "ray {k}: {hits:?}");
            for (h, z) in hits.iter().zip([1.0, 2.0]) {
                assert!((h.1 - Vec3::new(x, y, z)).length() < 1e-4, "ray {k}: {h:?}");
            }
            // On to the opaque sheet: blocked.
            assert!(scene.occluded(origin, Vec3::Z, 4.0, &mut |_, _, _| true));
            // A callback that stops at the first pane blocks the ray there, after one call.
            let mut calls = 0;
            assert!(scene.occluded(origin, Vec3::Z, 2.5, &mut |_, _, _| {
                calls += 1;
                false
            }));
            assert_eq!(calls, 1);
        }
    }

    #[test]
    fn a_packet_answers_as_its_rays_do_one_by_one() {
        // An opaque sheet at z = 3 and a see-through one at z = 1.5, both over x, y in 0..1;
        // rays from z = 0 up to 2 or 4, inside and beside the sheets, and undefined ones.
        let glass = sheet(7, 1.5);
        let built = ShadowScene::build(mesh(&sheet(5, 3.0)), mesh(&glass), 1).unwrap();
        assert!(built.packets, "this machine's Embree traces packets");
        // And as a library without packets answers them, one ray at a time.
        let mut single = ShadowScene::build(mesh(&sheet(5, 3.0)), mesh(&glass), 1).unwrap();
        single.packets = false;
        for scene in [built, single] {
            packet_answers_as_single_rays(&scene, &glass);
        }
    }

    fn packet_answers_as_single_rays(scene: &ShadowScene, glass: &[[Vec3; 3]]) {
        let rays: Vec<(Vec3, Vec3, f32)> = (0..29)
            .map(|k| {
                let x = -0.3 + 1.6 * (k as f32 * 0.618_034).fract();
                let y = 0.05 + 0.9 * (k as f32 * 0.414_213_5).fract();
                let t_max = match k % 7 {
                    0 => f32::NAN,
                    1 | 2 => 2.0,
                    _ => 4.0,
                };
                (Vec3::new(x, y, 0.0), Vec3::Z, t_max)
            })
            .collect();
        // The see-through pane lets rays through on odd triangles only.
        let pass = |i: u32| i % 2 == 1;
        for chunk in rays.chunks(PACKET) {
            let mut hits = Vec::new();
            let mut lanes = Vec::new();
            let packet = scene.occluded_packet(chunk, &mut |lane, i, bary| {
                let [a, b, c] = glass[i as usize];
                hits.push((lane, a * bary.x + b * bary.y + c * bary.z));
                lanes.push((lane, i));
                pass(i)
            });
            // Each see-through hit is told its own ray: the pane is hit straight above the
            // ray's origin.
            for &(lane, at) in &hits {
                let (origin, ..) = chunk[lane];
                let off = (at - Vec3::new(origin.x, origin.y, 1.5)).length();
                assert!(off < 1e-4, "lane {lane}: hit at {at}, ray from {origin}");
            }
            assert!(
                !hits.is_empty() || chunk.len() < PACKET,
                "the packet crosses the pane"
            );
            for (k, &(origin, dir, t_max)) in chunk.iter().enumerate() {
                let mut crossed = Vec::new();
                let alone = scene.occluded(origin, dir, t_max, &mut |_, i, _| {
                    crossed.push(i);
                    pass(i)
                });
                assert_eq!(packet[k], alone, "ray {k} of its packet: {:?}", chunk[k]);
                // The same see-through triangles, each told once, as the ray alone crosses:
                // a transmission is their product.
                let mut in_packet: Vec<u32> = lanes
                    .iter()
                    .filter(|&&(lane, _)| lane == k)
                    .map(|&(_, i)| i)
                    .collect();
                in_packet.sort_unstable();
                crossed.sort_unstable();
                assert_eq!(in_packet, crossed, "ray {k} of its packet: {:?}", chunk[k]);
            }
            assert!(packet[chunk.len()..].iter().all(|&b| !b));
        }
        let blocked = rays
            .iter()
            .filter(|r| scene.occluded(r.0, r.1, r.2, &mut |_, i, _| pass(i)));
        assert!(blocked.count() > 5, "the rays test something");
    }

    /// The twelve triangles of the unit cube's faces.
    fn cube() -> Vec<[Vec3; 3]> {
        let corner = |k: usize| Vec3::new((k & 1) as f32, (k >> 1 & 1) as f32, (k >> 2) as f32);
        // Each face's corners in order round it, by their index bits (x, y, z).
        let faces = [
            [0, 1, 3, 2],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 3, 7, 5],
        ];
        faces
            .iter()
            .flat_map(|f| {
                let [a, b, c, d] = f.map(corner);
                [[a, b, c], [a, c, d]]
            })
            .collect()
    }

    #[test]
    fn a_packet_tells_each_crossed_see_through_triangle_once_as_its_rays_alone() {
        // Rays from below a see-through cube to points above it, eight from each origin: each
        // enters and leaves it once. Embree's packets report some of those hits twice, which
        // would square their transmission.
        let scene = ShadowScene::build(Mesh::default(), mesh(&cube()), 1).unwrap();
        let mut state = 12345u32;
        let mut random = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        let mut crossings = 0;
        for _ in 0..500 {
            let origin = Vec3::new(-1.0 + 3.0 * random(), -0.5, -1.0 + 3.0 * random());
            let rays: Vec<(Vec3, Vec3, f32)> = (0..PACKET)
                .map(|_| {
                    let to = Vec3::new(0.2 + 0.6 * random(), 3.0, 0.2 + 0.6 * random()) - origin;
                    (origin, to.normalize(), to.length())
                })
                .collect();
            let mut told = Vec::new();
            let blocked = scene.occluded_packet(&rays, &mut |lane, i, _| {
                told.push((lane, i));
                true
            });
            assert_eq!(blocked, [false; PACKET]);
            for (k, &(origin, dir, t_max)) in rays.iter().enumerate() {
                let mut alone = Vec::new();
                assert!(!scene.occluded(origin, dir, t_max, &mut |_, i, _| {
                    alone.push(i);
                    true
                }));
                let mut in_packet: Vec<u32> =
                    told.iter().filter(|t| t.0 == k).map(|t| t.1).collect();
                in_packet.sort_unstable();
                alone.sort_unstable();
                assert_eq!(in_packet, alone, "ray {k}: {:?}", rays[k]);
                crossings += alone.len();
            }
        }
        assert!(crossings > 2000, "the rays cross the cube: {crossings}");
    }
}
