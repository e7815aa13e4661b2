//! The shim's C interface (shim/deep_exr_shim.h), one to one.

use std::os::raw::{c_char, c_float, c_int, c_uint, c_ulonglong};

#[repr(C)]
pub struct DeepExrWriter {
    _private: [u8; 0],
}

#[repr(C)]
pub struct DeepExrImage {
    _private: [u8; 0],
}

#[repr(C)]
#[derive(Debug, Default, Clone, Copy)]
pub struct DeepExrWindow {
    pub origin_x: c_int,
    pub origin_y: c_int,
    pub width: c_int,
    pub height: c_int,
    pub display_width: c_int,
    pub display_height: c_int,
}

extern "C" {
    pub fn deep_exr_create(
        path: *const c_char,
        window: *const DeepExrWindow,
        err: *mut c_char,
        err_len: c_int,
    ) -> *mut DeepExrWriter;
    pub fn deep_exr_write_rows(
        w: *mut DeepExrWriter,
        rows: c_int,
        counts: *const c_uint,
        samples: *const c_float,
        err: *mut c_char,
        err_len: c_int,
    ) -> c_int;
    pub fn deep_exr_close(w: *mut DeepExrWriter, err: *mut c_char, err_len: c_int) -> c_int;
    pub fn deep_exr_read(
        path: *const c_char,
        flatten: c_int,
        max_samples: c_ulonglong,
        err: *mut c_char,
        err_len: c_int,
    ) -> *mut DeepExrImage;
    pub fn deep_exr_image_window(img: *const DeepExrImage, window: *mut DeepExrWindow);
    pub fn deep_exr_image_samples(img: *const DeepExrImage) -> c_ulonglong;
    pub fn deep_exr_image_copy(
        img: *const DeepExrImage,
        counts: *mut c_uint,
        samples: *mut c_float,
    );
    pub fn deep_exr_image_free(img: *mut DeepExrImage);
}
