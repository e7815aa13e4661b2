//! The shadow triangles in an Embree 3 scene (the `embree` crate's raw `sys` bindings; the
//! crate's safe wrappers borrow their device, which a scene kept for a frame cannot).
//!
//! Two geometries: the opaque triangles, whose first hit ends a shadow ray inside Embree, and
//! the see-through ones (opacity below 1, texture alpha, cut-outs), whose every hit goes to an
//! occlusion filter that asks the caller whether the ray goes on. The scene is built at
//! medium quality (a binned SAH, no spatial splits), so each triangle sits in one leaf and the
//! filter sees each crossed triangle once (a high-quality build may report a hit twice, which
//! would count a transparent surface's opacity twice), and in robust mode, whose watertight
//! triangle test lets no ray slip through the seam between two triangles. Queries are
//! thread-safe on the committed scene; each carries its own callback in its context.

use std::ffi::{c_void, CString};
use std::sync::atomic::{AtomicIsize, Ordering};

use ::embree::sys::{
    rtcAttachGeometry, rtcCommitGeometry, rtcCommitScene, rtcGetDeviceError, rtcNewDevice,
    rtcNewGeometry, rtcNewScene, rtcOccluded1, rtcReleaseDevice, rtcReleaseGeometry,
    rtcReleaseScene, rtcSetDeviceMemoryMonitorFunction, rtcSetGeometryOccludedFilterFunction,
    rtcSetNewGeometryBuffer, rtcSetSceneBuildQuality, rtcSetSceneFlags, RTCBufferType,
    RTCBuildQuality, RTCDevice, RTCError, RTCFilterFunctionNArguments, RTCFormat, RTCGeometryType,
    RTCIntersectContext, RTCIntersectContextFlags, RTCRay, RTCScene, RTCSceneFlags,
};
use glam::Vec3;

/// Embree could not make the scene (an unsupported CPU, or out of memory).
#[derive(Debug, thiserror::Error)]
#[error("Embree could not build the shadow scene: {0}")]
pub struct EmbreeError(String);

/// The id kept for a kind of triangle the scene has none of.
const NO_GEOMETRY: u32 = u32::MAX;

/// A committed Embree scene of shadow triangles, with its own device.
pub struct ShadowScene {
    device: RTCDevice,
    scene: RTCScene,
    /// The see-through triangles' geometry id ([`NO_GEOMETRY`] when there are none).
    see_through: u32,
    /// Bytes Embree holds for this device (its memory monitor's running total), boxed so the
    /// monitor's pointer to it stays put.
    allocated: Box<AtomicIsize>,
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

/// A ray query's context: Embree's, then the callback the occlusion filter calls (Embree hands
/// the filter the context pointer the query was given, so it can be cast back).
#[repr(C)]
struct Query<'a> {
    base: RTCIntersectContext,
    on_see_through: &'a mut dyn FnMut(u32, Vec3) -> bool,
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

/// The see-through geometry's occlusion filter: hands each hit (triangle index, barycentric
/// weights of its corners) to the query's callback and rejects the hit, so traversal goes on,
/// when the callback says the ray gets through.
unsafe extern "C" fn filter_see_through(args: *const RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for `N` rays; the context is the `Query` that
    // `ShadowScene::occluded` made for this (single-ray) query.
    unsafe {
        let args = &*args;
        let query = &mut *(args.context as *mut Query);
        let n = args.N as usize;
        let hit = args.hit as *const f32;
        for i in 0..n {
            let valid = args.valid.add(i);
            if *valid == 0 {
                continue;
            }
            // RTCHitN is a structure of arrays: Ng x, y, z, u, v, primID, geomID, ...
            let u = *hit.add(3 * n + i);
            let v = *hit.add(4 * n + i);
            let prim = *(hit.add(5 * n + i) as *const u32);
            if (query.on_see_through)(prim, Vec3::new(1.0 - u - v, u, v)) {
                *valid = 0;
            }
        }
    }
}

impl ShadowScene {
    /// Builds the scene over `opaque` and `see_through` triangles on `threads` threads.
    pub fn build(
        opaque: &[[Vec3; 3]],
        see_through: &[[Vec3; 3]],
        threads: usize,
    ) -> Result<ShadowScene, EmbreeError> {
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
                see_through: NO_GEOMETRY,
                allocated,
            };
            if scene.is_null() {
                return Err(shadows.error("no scene"));
            }
            rtcSetSceneBuildQuality(scene, RTCBuildQuality::MEDIUM);
            rtcSetSceneFlags(scene, RTCSceneFlags::ROBUST);
            shadows.attach(opaque, false)?;
            shadows.see_through = shadows.attach(see_through, true)?;
            rtcCommitScene(scene);
            match rtcGetDeviceError(device) {
                RTCError::NONE => Ok(shadows),
                _ => Err(shadows.error("commit")),
            }
        }
    }

    /// Attaches `triangles` as one geometry (with the see-through filter when `filtered`) and
    /// returns its id, or [`NO_GEOMETRY`] when there are none.
    unsafe fn attach(
        &mut self,
        triangles: &[[Vec3; 3]],
        filtered: bool,
    ) -> Result<u32, EmbreeError> {
        if triangles.is_empty() {
            return Ok(NO_GEOMETRY);
        }
        // SAFETY: the buffers are made for 3 vertices and one index triple per triangle, and
        // written within those counts; `rtcSetNewGeometryBuffer` pads the vertex buffer for
        // Embree's 16-byte loads.
        unsafe {
            let geometry = rtcNewGeometry(self.device, RTCGeometryType::TRIANGLE);
            if geometry.is_null() {
                return Err(self.error("no geometry"));
            }
            let n = triangles.len();
            let vertices = rtcSetNewGeometryBuffer(
                geometry,
                RTCBufferType::VERTEX,
                0,
                RTCFormat::FLOAT3,
                12,
                3 * n,
            ) as *mut [f32; 3];
            let indices =
                rtcSetNewGeometryBuffer(geometry, RTCBufferType::INDEX, 0, RTCFormat::UINT3, 12, n)
                    as *mut [u32; 3];
            if vertices.is_null() || indices.is_null() {
                rtcReleaseGeometry(geometry);
                return Err(self.error("no buffers"));
            }
            for (i, t) in triangles.iter().enumerate() {
                for (c, p) in t.iter().enumerate() {
                    vertices.add(3 * i + c).write(p.to_array());
                }
                let k = 3 * i as u32;
                indices.add(i).write([k, k + 1, k + 2]);
            }
            if filtered {
                rtcSetGeometryOccludedFilterFunction(geometry, Some(filter_see_through));
            }
            rtcCommitGeometry(geometry);
            let id = rtcAttachGeometry(self.scene, geometry);
            // The scene holds its own reference.
            rtcReleaseGeometry(geometry);
            Ok(id)
        }
    }

    /// The device's last error, as an [`EmbreeError`] saying what step failed.
    fn error(&self, step: &str) -> EmbreeError {
        // SAFETY: the device is live.
        let code = unsafe { rtcGetDeviceError(self.device) };
        EmbreeError(format!("{step} ({code:?})"))
    }

    /// Bytes Embree holds for the scene (its hierarchy and triangle buffers).
    pub fn bytes(&self) -> usize {
        self.allocated.load(Ordering::Relaxed).max(0) as usize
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
        on_see_through: &mut dyn FnMut(u32, Vec3) -> bool,
    ) -> bool {
        // An empty or undefined segment crosses nothing (Embree leaves such a ray's far end
        // as it was, which could read as blocked below).
        if t_max.is_nan() || t_max <= 0.0 || !origin.is_finite() || !dir.is_finite() {
            return false;
        }
        let mut query = Query {
            base: RTCIntersectContext {
                flags: RTCIntersectContextFlags::INCOHERENT,
                filter: None,
                instID: [u32::MAX; 1],
            },
            on_see_through,
        };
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
    fn rays_through_a_shared_edge_never_slip_through() {
        // Two triangles sharing the diagonal of a quad; rays aimed exactly at the diagonal.
        let (p00, p10, p01, p11) = (
            Vec3::new(-1.0, -1.0, 3.0),
            Vec3::new(1.0, -1.0, 3.3),
            Vec3::new(-1.0, 1.0, 2.7),
            Vec3::new(1.0, 1.0, 3.0),
        );
        let scene = ShadowScene::build(&[[p00, p10, p01], [p10, p11, p01]], &[], 1).unwrap();
        let origin = Vec3::new(0.01, -0.02, 0.0);
        for i in 0..=200 {
            let target = p10.lerp(p01, i as f32 / 200.0);
            let blocked = scene.occluded(origin, target - origin, 2.0, &mut |_, _| true);
            assert!(blocked, "ray {i} slipped through the shared edge");
        }
        // Rays stopping short of the quad, or passing beside it, are not blocked, nor are
        // empty or undefined segments.
        assert!(!scene.occluded(origin, Vec3::Z, 2.5, &mut |_, _| true));
        for t_max in [0.0, -1.0, f32::NAN] {
            assert!(!scene.occluded(origin, Vec3::Z, t_max, &mut |_, _| true));
        }
        assert!(!scene.occluded(Vec3::NAN, Vec3::Z, 10.0, &mut |_, _| true));
        assert!(!scene.occluded(Vec3::new(5.0, 0.0, 0.0), Vec3::Z, 10.0, &mut |_, _| true));
    }

    #[test]
    fn see_through_hits_are_each_reported_once_with_their_corners_weights() {
        // Two see-through sheets (800 and 338 triangles) and an opaque one behind them.
        let mut glass = sheet(20, 1.0);
        let front = glass.len() as u32;
        glass.extend(sheet(13, 2.0));
        let scene = ShadowScene::build(&sheet(5, 3.0), &glass, 2).unwrap();
        assert!(scene.bytes() > glass.len() * 36, "{} bytes", scene.bytes());
        for k in 0..300 {
            let x = 0.02 + 0.96 * (k as f32 * 0.618_034).fract();
            let y = 0.02 + 0.96 * (k as f32 * 0.414_213_5).fract();
            let origin = Vec3::new(x, y, 0.0);
            let mut hits = Vec::new();
            let mut record = |i: u32, bary: Vec3| {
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
            assert!(scene.occluded(origin, Vec3::Z, 4.0, &mut |_, _| true));
            // A callback that stops at the first pane blocks the ray there, after one call.
            let mut calls = 0;
            assert!(scene.occluded(origin, Vec3::Z, 2.5, &mut |_, _| {
                calls += 1;
                false
            }));
            assert_eq!(calls, 1);
        }
    }
}
