// Thin C shim over OpenSubdiv 3 (Far): topology refiner from a descriptor, feature-adaptive
// refinement, a patch table with B-spline-basis end caps and face-varying channels, the
// refined and end-cap points, and OpenSubdiv's own evaluation (for checks). No exception and
// no OpenSubdiv error message crosses the C boundary: both become an error string.

#include "osd_shim.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/patchTable.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/stencilTable.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

using namespace OpenSubdiv;

namespace {

struct Point3 {
    float p[3];
    void Clear(void * = 0) { p[0] = p[1] = p[2] = 0.0f; }
    void AddWithWeight(Point3 const &s, float w) {
        p[0] += w * s.p[0];
        p[1] += w * s.p[1];
        p[2] += w * s.p[2];
    }
};

// A face-varying value: up to OSD_MAX_FVAR_WIDTH floats (st uses 2, colours 4).
struct PointN {
    float p[OSD_MAX_FVAR_WIDTH];
    void Clear(void * = 0) {
        for (float &x : p) x = 0.0f;
    }
    void AddWithWeight(PointN const &s, float w) {
        for (int k = 0; k < OSD_MAX_FVAR_WIDTH; ++k) p[k] += w * s.p[k];
    }
};

// One face-varying channel's refined values and end-cap local values.
struct FVar {
    int width;
    std::vector<PointN> values;
};

// OpenSubdiv reports topology errors through a global callback; the message of the last one
// on this thread is kept for the caller.
thread_local std::string g_error;

void on_error(Far::ErrorType, const char *message) {
    if (g_error.empty()) g_error = message ? message : "unknown OpenSubdiv error";
}

void on_warning(const char *) {}

void set_err(char *err, int len, const std::string &msg) {
    if (!err || len <= 0) return;
    std::snprintf(err, (size_t)len, "%s", msg.c_str());
}

// `fvar`: room for the descriptor's channels, or NULL to build without them.
Far::TopologyRefiner *make_refiner(const osd_desc *d, Far::TopologyDescriptor::FVarChannel *fvar) {
    Far::SetErrorCallback(on_error);
    Far::SetWarningCallback(on_warning);
    typedef Far::TopologyDescriptor Descriptor;
    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation((Sdc::Options::VtxBoundaryInterpolation)d->boundary);
    sdc.SetFVarLinearInterpolation((Sdc::Options::FVarLinearInterpolation)d->fvar_interpolation);
    Descriptor desc;
    desc.numVertices = d->num_vertices;
    desc.numFaces = d->num_faces;
    desc.numVertsPerFace = d->verts_per_face;
    desc.vertIndicesPerFace = d->vert_indices;
    desc.numCreases = d->num_creases;
    desc.creaseVertexIndexPairs = d->crease_pairs;
    desc.creaseWeights = d->crease_weights;
    desc.numCorners = d->num_corners;
    desc.cornerVertexIndices = d->corner_indices;
    desc.cornerWeights = d->corner_weights;
    desc.numHoles = d->num_holes;
    desc.holeIndices = d->hole_indices;
    if (fvar && d->num_fvar_channels > 0) {
        for (int c = 0; c < d->num_fvar_channels; ++c) {
            fvar[c].numValues = d->fvar_channels[c].num_values;
            fvar[c].valueIndices = d->fvar_channels[c].indices;
        }
        desc.numFVarChannels = d->num_fvar_channels;
        desc.fvarChannels = fvar;
    }
    Far::TopologyRefinerFactory<Descriptor>::Options options(Sdc::SCHEME_CATMARK, sdc);
    return Far::TopologyRefinerFactory<Descriptor>::Create(desc, options);
}

}  // namespace

struct osd_mesh {
    std::unique_ptr<Far::TopologyRefiner> refiner;
    std::unique_ptr<Far::PatchTable> patches;
    std::vector<Far::PatchTable::PatchHandle> handles;
    std::vector<Point3> points;
    std::vector<FVar> fvar;  // one per face-varying channel
    std::vector<float> cage;  // the cage points, for limit stencils
};

// The refined vertices and end-cap local points of `m` for cage positions `points` (3 floats
// per cage vertex): the primvar refinement level by level, then the patch table's local points.
static void refine_points(const osd_mesh &m, const float *points, std::vector<Point3> &out) {
    const Far::TopologyRefiner &r = *m.refiner;
    const Far::PatchTable &pt = *m.patches;
    int nrefined = r.GetNumVerticesTotal();
    int nlocal = pt.GetNumLocalPoints();
    out.resize((size_t)nrefined + (size_t)nlocal);
    std::memcpy(&out[0], points, sizeof(float) * 3 * (size_t)r.GetLevel(0).GetNumVertices());
    Far::PrimvarRefiner primvar(r);
    Point3 *src = &out[0];
    for (int level = 1; level <= r.GetMaxLevel(); ++level) {
        Point3 *dst = src + r.GetLevel(level - 1).GetNumVertices();
        primvar.Interpolate(level, src, dst);
        src = dst;
    }
    if (nlocal) pt.ComputeLocalPointValues(&out[0], &out[nrefined]);
}

extern "C" {

osd_mesh *osd_build(const osd_desc *d, const float *points, char *err, int err_len) {
    g_error.clear();
    try {
        std::unique_ptr<osd_mesh> m(new osd_mesh);
        if (d->num_fvar_channels < 0 || d->num_fvar_channels > OSD_MAX_FVAR_CHANNELS) {
            set_err(err, err_len, "too many face-varying channels");
            return nullptr;
        }
        for (int c = 0; c < d->num_fvar_channels; ++c) {
            const osd_fvar_channel &ch = d->fvar_channels[c];
            if (ch.width < 1 || ch.width > OSD_MAX_FVAR_WIDTH || ch.num_values < 1 || !ch.values ||
                !ch.indices) {
                set_err(err, err_len, "a face-varying channel is malformed");
                return nullptr;
            }
        }
        Far::TopologyDescriptor::FVarChannel channels[OSD_MAX_FVAR_CHANNELS];
        bool has_fvar = d->num_fvar_channels > 0;
        m->refiner.reset(make_refiner(d, has_fvar ? channels : nullptr));
        if (!m->refiner) {
            set_err(err, err_len, g_error.empty() ? "OpenSubdiv rejected the topology" : g_error);
            return nullptr;
        }
        Far::PatchTableFactory::Options options(d->isolation_level);
        options.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_BSPLINE_BASIS);
        options.useInfSharpPatch = true;
        options.generateVaryingTables = false;
        options.generateFVarTables = has_fvar;
        options.generateFVarLegacyLinearPatches = false;
        m->refiner->RefineAdaptive(options.GetRefineAdaptiveOptions());
        m->patches.reset(Far::PatchTableFactory::Create(*m->refiner, options));
        if (!m->patches) {
            set_err(err, err_len, g_error.empty() ? "no patch table" : g_error);
            return nullptr;
        }
        if (!g_error.empty()) {
            set_err(err, err_len, g_error);
            return nullptr;
        }
        const Far::PatchTable &pt = *m->patches;
        // Handles as Far::PatchMap makes them: absolute patch index, offset within the array.
        for (int a = 0, k = 0; a < pt.GetNumPatchArrays(); ++a) {
            int ncv = pt.GetPatchArrayDescriptor(a).GetNumControlVertices();
            for (int i = 0; i < pt.GetNumPatches(a); ++i, ++k) {
                Far::PatchTable::PatchHandle h;
                h.arrayIndex = a;
                h.patchIndex = k;
                h.vertIndex = i * ncv;
                m->handles.push_back(h);
            }
        }
        Far::TopologyRefiner &r = *m->refiner;
        m->cage.assign(points, points + 3 * (size_t)d->num_vertices);
        refine_points(*m, points, m->points);
        Far::PrimvarRefiner primvar(r);
        for (int c = 0; c < d->num_fvar_channels; ++c) {
            const osd_fvar_channel &ch = d->fvar_channels[c];
            int nfv = r.GetNumFVarValuesTotal(c);
            int nfl = pt.GetNumLocalPointsFaceVarying(c);
            FVar fv;
            fv.width = ch.width;
            fv.values.resize((size_t)nfv + (size_t)nfl);
            for (int k = 0; k < ch.num_values; ++k) {
                fv.values[(size_t)k].Clear();
                std::memcpy(fv.values[(size_t)k].p, ch.values + (size_t)k * (size_t)ch.width,
                            sizeof(float) * (size_t)ch.width);
            }
            PointN *fs = &fv.values[0];
            for (int level = 1; level <= r.GetMaxLevel(); ++level) {
                PointN *fd = fs + r.GetLevel(level - 1).GetNumFVarValues(c);
                primvar.InterpolateFaceVarying(level, fs, fd, c);
                fs = fd;
            }
            if (nfl) pt.ComputeLocalPointValuesFaceVarying(&fv.values[0], &fv.values[nfv], c);
            m->fvar.push_back(std::move(fv));
        }
        if (!g_error.empty()) {
            set_err(err, err_len, g_error);
            return nullptr;
        }
        return m.release();
    } catch (const std::exception &e) {
        set_err(err, err_len, std::string("OpenSubdiv: ") + e.what());
    } catch (...) {
        set_err(err, err_len, "OpenSubdiv threw an unknown exception");
    }
    return nullptr;
}

void osd_free(osd_mesh *m) { delete m; }

int osd_num_patches(const osd_mesh *m) { return (int)m->handles.size(); }

int osd_num_points(const osd_mesh *m) { return (int)m->points.size(); }

void osd_points(const osd_mesh *m, float *out) {
    if (!m->points.empty()) std::memcpy(out, &m->points[0], sizeof(float) * 3 * m->points.size());
}

int osd_refine(const osd_mesh *m, const float *points, float *out, char *err, int err_len) {
    try {
        std::vector<Point3> refined;
        refine_points(*m, points, refined);
        if (!refined.empty()) std::memcpy(out, &refined[0], sizeof(float) * 3 * refined.size());
        return 1;
    } catch (const std::exception &e) {
        set_err(err, err_len, std::string("OpenSubdiv: ") + e.what());
    } catch (...) {
        set_err(err, err_len, "OpenSubdiv threw an unknown exception");
    }
    return 0;
}

void osd_get_patch(const osd_mesh *m, int i, osd_patch *out) {
    const Far::PatchTable &pt = *m->patches;
    const Far::PatchTable::PatchHandle &h = m->handles[(size_t)i];
    Far::ConstIndexArray cvs = pt.GetPatchVertices(h);
    Far::PatchParam param = pt.GetPatchParam(h);
    out->num_cvs = cvs.size() < 16 ? cvs.size() : 16;
    for (int k = 0; k < 16; ++k) out->cvs[k] = k < cvs.size() ? cvs[k] : -1;
    out->ptex_face = param.GetFaceId();
    out->u = param.GetU();
    out->v = param.GetV();
    out->depth = param.GetDepth();
    out->non_quad_root = param.NonQuadRoot() ? 1 : 0;
    out->boundary = param.GetBoundary();
    out->regular = param.IsRegular() ? 1 : 0;
}

int osd_eval_patch(const osd_mesh *m, int i, float s, float t, float *p, float *ds, float *dt) {
    try {
        float wp[20], wu[20], wv[20];
        const Far::PatchTable::PatchHandle &h = m->handles[(size_t)i];
        m->patches->EvaluateBasis(h, s, t, wp, wu, wv);
        Far::ConstIndexArray cvs = m->patches->GetPatchVertices(h);
        for (int c = 0; c < 3; ++c) p[c] = ds[c] = dt[c] = 0.0f;
        for (int k = 0; k < cvs.size(); ++k) {
            const float *q = m->points[(size_t)cvs[k]].p;
            for (int c = 0; c < 3; ++c) {
                p[c] += wp[k] * q[c];
                ds[c] += wu[k] * q[c];
                dt[c] += wv[k] * q[c];
            }
        }
        return 1;
    } catch (...) {
        return 0;
    }
}

int osd_eval_fvar(const osd_mesh *m, int channel, int i, float s, float t, float *out) {
    if (channel < 0 || (size_t)channel >= m->fvar.size()) return 0;
    try {
        const FVar &fv = m->fvar[(size_t)channel];
        float wp[20], wu[20], wv[20];
        const Far::PatchTable::PatchHandle &h = m->handles[(size_t)i];
        m->patches->EvaluateBasisFaceVarying(h, s, t, wp, wu, wv, 0, 0, 0, channel);
        Far::ConstIndexArray cvs = m->patches->GetPatchFVarValues(h, channel);
        for (int c = 0; c < fv.width; ++c) out[c] = 0.0f;
        for (int k = 0; k < cvs.size(); ++k) {
            const float *q = fv.values[(size_t)cvs[k]].p;
            for (int c = 0; c < fv.width; ++c) out[c] += wp[k] * q[c];
        }
        return 1;
    } catch (...) {
        return 0;
    }
}

int osd_limit_stencil(const osd_mesh *m, int ptex, float s, float t, float *p, float *ds,
                      float *dt, char *err, int err_len) {
    g_error.clear();
    try {
        Far::LimitStencilTableFactory::LocationArray loc;
        loc.ptexIdx = ptex;
        loc.numLocations = 1;
        loc.s = &s;
        loc.t = &t;
        Far::LimitStencilTableFactory::LocationArrayVec locs(1, loc);
        std::unique_ptr<const Far::LimitStencilTable> table(
            Far::LimitStencilTableFactory::Create(*m->refiner, locs));
        if (!table || table->GetNumStencils() != 1) {
            set_err(err, err_len, g_error.empty() ? "no limit stencil" : g_error);
            return 0;
        }
        Far::LimitStencil st = table->GetLimitStencil(0);
        for (int c = 0; c < 3; ++c) p[c] = ds[c] = dt[c] = 0.0f;
        for (int k = 0; k < st.GetSize(); ++k) {
            const float *q = &m->cage[3 * (size_t)st.GetVertexIndices()[k]];
            for (int c = 0; c < 3; ++c) {
                p[c] += st.GetWeights()[k] * q[c];
                ds[c] += st.GetDuWeights()[k] * q[c];
                dt[c] += st.GetDvWeights()[k] * q[c];
            }
        }
        return 1;
    } catch (const std::exception &e) {
        set_err(err, err_len, std::string("OpenSubdiv: ") + e.what());
    } catch (...) {
        set_err(err, err_len, "OpenSubdiv threw an unknown exception");
    }
    return 0;
}

int osd_uniform_points(const osd_desc *d, const float *points, int level, float *out, int max,
                       char *err, int err_len) {
    g_error.clear();
    try {
        std::unique_ptr<Far::TopologyRefiner> r(make_refiner(d, nullptr));
        if (!r) {
            set_err(err, err_len, g_error.empty() ? "OpenSubdiv rejected the topology" : g_error);
            return -1;
        }
        r->RefineUniform(Far::TopologyRefiner::UniformOptions(level));
        std::vector<Point3> v((size_t)r->GetNumVerticesTotal());
        std::memcpy(&v[0], points, sizeof(float) * 3 * (size_t)d->num_vertices);
        Far::PrimvarRefiner primvar(*r);
        Point3 *src = &v[0];
        for (int l = 1; l <= level; ++l) {
            Point3 *dst = src + r->GetLevel(l - 1).GetNumVertices();
            primvar.Interpolate(l, src, dst);
            src = dst;
        }
        int n = r->GetLevel(level).GetNumVertices();
        for (int k = 0; k < n && k < max; ++k) std::memcpy(out + 3 * k, src[k].p, sizeof(float) * 3);
        return n;
    } catch (const std::exception &e) {
        set_err(err, err_len, std::string("OpenSubdiv: ") + e.what());
    } catch (...) {
        set_err(err, err_len, "OpenSubdiv threw an unknown exception");
    }
    return -1;
}

}  // extern "C"
