//! The shim's C interface (shim/osd_shim.h), one to one.

use std::os::raw::{c_char, c_float, c_int};

#[repr(C)]
pub struct OsdMesh {
    _private: [u8; 0],
}

#[repr(C)]
pub struct OsdFvarChannel {
    pub num_values: c_int,
    pub width: c_int,
    pub values: *const c_float,
    pub indices: *const c_int,
}

#[repr(C)]
pub struct OsdDesc {
    pub num_vertices: c_int,
    pub num_faces: c_int,
    pub verts_per_face: *const c_int,
    pub vert_indices: *const c_int,
    pub num_creases: c_int,
    pub crease_pairs: *const c_int,
    pub crease_weights: *const c_float,
    pub num_corners: c_int,
    pub corner_indices: *const c_int,
    pub corner_weights: *const c_float,
    pub num_holes: c_int,
    pub hole_indices: *const c_int,
    pub boundary: c_int,
    pub fvar_interpolation: c_int,
    pub num_fvar_channels: c_int,
    pub fvar_channels: *const OsdFvarChannel,
    pub isolation_level: c_int,
}

#[repr(C)]
#[derive(Default)]
pub struct OsdPatch {
    pub cvs: [c_int; 16],
    pub num_cvs: c_int,
    pub ptex_face: c_int,
    pub u: c_int,
    pub v: c_int,
    pub depth: c_int,
    pub non_quad_root: c_int,
    pub boundary: c_int,
    pub regular: c_int,
}

extern "C" {
    pub fn osd_build(
        desc: *const OsdDesc,
        points: *const c_float,
        err: *mut c_char,
        err_len: c_int,
    ) -> *mut OsdMesh;
    pub fn osd_free(m: *mut OsdMesh);
    pub fn osd_num_patches(m: *const OsdMesh) -> c_int;
    pub fn osd_num_points(m: *const OsdMesh) -> c_int;
    pub fn osd_points(m: *const OsdMesh, out: *mut c_float);
    pub fn osd_refine(
        m: *const OsdMesh,
        points: *const c_float,
        out: *mut c_float,
        err: *mut c_char,
        err_len: c_int,
    ) -> c_int;
    pub fn osd_get_patch(m: *const OsdMesh, i: c_int, out: *mut OsdPatch);
    pub fn osd_eval_patch(
        m: *const OsdMesh,
        i: c_int,
        s: c_float,
        t: c_float,
        p: *mut c_float,
        ds: *mut c_float,
        dt: *mut c_float,
    ) -> c_int;
    pub fn osd_eval_fvar(
        m: *const OsdMesh,
        channel: c_int,
        i: c_int,
        s: c_float,
        t: c_float,
        out: *mut c_float,
    ) -> c_int;
    pub fn osd_limit_stencil(
        m: *const OsdMesh,
        ptex: c_int,
        s: c_float,
        t: c_float,
        p: *mut c_float,
        ds: *mut c_float,
        dt: *mut c_float,
        err: *mut c_char,
        err_len: c_int,
    ) -> c_int;
    pub fn osd_uniform_points(
        desc: *const OsdDesc,
        points: *const c_float,
        level: c_int,
        out: *mut c_float,
        max: c_int,
        err: *mut c_char,
        err_len: c_int,
    ) -> c_int;
}
