/* C interface of the OpenSubdiv shim used by the reyes-osd crate. Every function catches C++
 * exceptions; errors are returned as a message in the caller's buffer. */
#ifndef REYES_OSD_SHIM_H
#define REYES_OSD_SHIM_H
#ifdef __cplusplus
extern "C" {
#endif

typedef struct osd_mesh osd_mesh;

/* Most face-varying channels, and most floats per face-varying value. */
#define OSD_MAX_FVAR_CHANNELS 2
#define OSD_MAX_FVAR_WIDTH 4

/* A face-varying channel: `num_values` values of `width` floats, one index per face-vertex. */
typedef struct {
    int num_values;
    int width;                  /* 1..OSD_MAX_FVAR_WIDTH */
    const float *values;
    const int *indices;
} osd_fvar_channel;

/* A Catmull-Clark cage, as Far::TopologyDescriptor takes it, plus options. */
typedef struct {
    int num_vertices;
    int num_faces;
    const int *verts_per_face;
    const int *vert_indices;
    int num_creases;            /* crease edges */
    const int *crease_pairs;    /* 2 per crease edge */
    const float *crease_weights;
    int num_corners;
    const int *corner_indices;
    const float *corner_weights;
    int num_holes;
    const int *hole_indices;
    int boundary;               /* Sdc::Options::VtxBoundaryInterpolation */
    int fvar_interpolation;     /* Sdc::Options::FVarLinearInterpolation, every channel's */
    int num_fvar_channels;      /* 0..OSD_MAX_FVAR_CHANNELS */
    const osd_fvar_channel *fvar_channels;
    int isolation_level;        /* 1..10 */
} osd_desc;

/* One patch of the patch table. */
typedef struct {
    int cvs[16];       /* indices into osd_points, row-major with u fastest */
    int num_cvs;       /* 16 for B-spline patches */
    int ptex_face;
    int u, v, depth, non_quad_root;
    int boundary;      /* boundary mask: bit 0 v=0, 1 u=1, 2 v=1, 3 u=0 */
    int regular;       /* 1 for a regular patch, 0 for an end cap */
} osd_patch;

/* Builds refiner, adaptive refinement, patch table (B-spline end caps), every point and every
 * face-varying channel's refined values. `points` holds 3 floats per cage vertex. Returns NULL
 * with a message in `err` on failure. */
osd_mesh *osd_build(const osd_desc *desc, const float *points, char *err, int err_len);
void osd_free(osd_mesh *m);

int osd_num_patches(const osd_mesh *m);
int osd_num_points(const osd_mesh *m);
/* Copies 3 floats per point (refined vertices then end-cap local points). */
void osd_points(const osd_mesh *m, float *out);
/* The points osd_points gives, for other positions of the same cage (`points`: 3 floats per
 * cage vertex; `out`: osd_num_points points), so a deforming cage keeps one topology and one
 * patch table. Returns 0 with a message in `err` on failure. */
int osd_refine(const osd_mesh *m, const float *points, float *out, char *err, int err_len);
void osd_get_patch(const osd_mesh *m, int i, osd_patch *out);
/* OpenSubdiv's own evaluation of patch i at ptex-face coordinates (s, t): position and
 * derivatives with respect to s and t. */
int osd_eval_patch(const osd_mesh *m, int i, float s, float t, float *p, float *ds, float *dt);
/* The value of face-varying channel `channel` (its width floats into `out`) of patch i at ptex
 * coordinates (s, t). Returns 0 without that channel. */
int osd_eval_fvar(const osd_mesh *m, int channel, int i, float s, float t, float *out);
/* Limit position and derivatives at (s, t) of ptex face `ptex` through
 * Far::LimitStencilTableFactory (independent of the patch table above). */
int osd_limit_stencil(const osd_mesh *m, int ptex, float s, float t, float *p, float *ds,
                      float *dt, char *err, int err_len);
/* Points of uniform refinement to `level` (a new refiner of the same cage): writes up to
 * `max` points (3 floats each) and returns how many the level has, or -1 on failure. */
int osd_uniform_points(const osd_desc *desc, const float *points, int level, float *out,
                       int max, char *err, int err_len);

#ifdef __cplusplus
}
#endif
#endif
