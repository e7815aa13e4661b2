/* C interface of the OpenEXR deep-image shim used by the reyes-deep-exr crate. Every function
 * catches C++ exceptions; errors are returned as a message in the caller's buffer and a null
 * handle or a non-zero status. */
#ifndef REYES_DEEP_EXR_SHIM_H
#define REYES_DEEP_EXR_SHIM_H
#ifdef __cplusplus
extern "C" {
#endif

/* Floats per deep sample, interleaved: R, G, B, A (premultiplied), Z, ZBack. */
#define DEEP_EXR_FLOATS 6

typedef struct deep_exr_writer deep_exr_writer;
typedef struct deep_exr_image deep_exr_image;

/* Where the pixels lie: the data window (origin and size) inside the display window
 * (0, 0 to display_width - 1, display_height - 1). */
typedef struct {
    int origin_x, origin_y;
    int width, height;
    int display_width, display_height;
} deep_exr_window;

/* Opens `path` for a deep scanline file (ZIPS compression) with float channels R, G, B, A, Z and
 * ZBack. */
deep_exr_writer *deep_exr_create(const char *path, const deep_exr_window *window, char *err,
                                 int err_len);
/* Writes the next `rows` scanlines: `counts` holds rows * width sample counts and `samples`
 * their samples, DEEP_EXR_FLOATS each, pixel after pixel. Returns 0 on success. */
int deep_exr_write_rows(deep_exr_writer *w, int rows, const unsigned int *counts,
                        const float *samples, char *err, int err_len);
/* Closes the file (writing its offset table). Returns 0 on success; frees `w` either way. */
int deep_exr_close(deep_exr_writer *w, char *err, int err_len);

/* Reads a deep scanline file: its samples when `flatten` is 0, or, when 1, each pixel
 * composited front to back by OpenEXR's CompositeDeepScanLine into one sample (RGBA, Z of the
 * nearest, ZBack 0). Refuses files with more than `max_samples` samples. */
deep_exr_image *deep_exr_read(const char *path, int flatten, unsigned long long max_samples,
                              char *err, int err_len);
/* The image's window, and its sample count (one per pixel for a flattened image). */
void deep_exr_image_window(const deep_exr_image *img, deep_exr_window *window);
unsigned long long deep_exr_image_samples(const deep_exr_image *img);
/* Copies the per-pixel counts (width * height) and the samples (DEEP_EXR_FLOATS each). */
void deep_exr_image_copy(const deep_exr_image *img, unsigned int *counts, float *samples);
void deep_exr_image_free(deep_exr_image *img);

#ifdef __cplusplus
}
#endif
#endif
