// The OpenEXR deep-image shim: deep scanline files written a band of rows at a time, and read
// back (as samples, or flattened by OpenEXR's own CompositeDeepScanLine). C++ exceptions
// become error messages in the caller's buffer; nothing throws across the C interface.

#include "deep_exr_shim.h"

#include <ImfChannelList.h>
#include <ImfCompositeDeepScanLine.h>
#include <ImfDeepFrameBuffer.h>
#include <ImfDeepScanLineInputFile.h>
#include <ImfDeepScanLineOutputFile.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfPartType.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace OPENEXR_IMF_NAMESPACE;
using IMATH_NAMESPACE::Box2i;
using IMATH_NAMESPACE::V2i;

const char *const CHANNELS[DEEP_EXR_FLOATS] = {"R", "G", "B", "A", "Z", "ZBack"};

void fail(char *err, int len, const std::string &msg) {
    if (err && len > 0) {
        std::snprintf(err, (size_t)len, "%s", msg.c_str());
    }
}

// Runs `body`, turning any exception into a message in `err` and the result `failed`.
template <typename T, typename F>
T guarded(char *err, int len, T failed, F body) {
    try {
        return body();
    } catch (const std::exception &e) {
        fail(err, len, e.what());
    } catch (...) {
        fail(err, len, "unknown OpenEXR error");
    }
    return failed;
}

// Per-pixel pointers into interleaved samples, one array per channel, as DeepSlice wants them.
struct Pointers {
    std::vector<char *> channel[DEEP_EXR_FLOATS];

    // Points each pixel's entry at its first sample (null when `samples` is). Arrays already of
    // `pixels` entries keep their storage, so a frame buffer that holds them stays valid.
    void point(size_t pixels, const unsigned int *counts, const float *samples) {
        for (auto &c : channel) {
            c.resize(pixels);
        }
        size_t offset = 0;
        for (size_t p = 0; p < pixels; ++p) {
            for (int c = 0; c < DEEP_EXR_FLOATS; ++c) {
                channel[c][p] =
                    samples ? (char *)(samples + offset * DEEP_EXR_FLOATS + c) : nullptr;
            }
            offset += counts[p];
        }
    }
};

// A base pointer such that base + x * x_stride + y * y_stride addresses element
// (x - min_x) + (y - first_row) * width of `data`: OpenEXR addresses frame buffers by absolute
// pixel coordinates.
char *based(const void *data, size_t element, int min_x, int first_row, int width) {
    const long long shift = (long long)min_x + (long long)first_row * width;
    return (char *)data - shift * (long long)element;
}

// The frame buffer of `counts` and, unless `ptrs` is null, the samples they point at.
DeepFrameBuffer frame_buffer(int min_x, int first_row, int width, const unsigned int *counts,
                             Pointers *ptrs) {
    DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Slice(UINT, based(counts, sizeof(unsigned int), min_x, first_row, width),
                                    sizeof(unsigned int), sizeof(unsigned int) * width));
    for (int c = 0; ptrs && c < DEEP_EXR_FLOATS; ++c) {
        fb.insert(CHANNELS[c],
                  DeepSlice(FLOAT, based(ptrs->channel[c].data(), sizeof(char *), min_x, first_row, width),
                            sizeof(char *), sizeof(char *) * width, sizeof(float) * DEEP_EXR_FLOATS));
    }
    return fb;
}

}  // namespace

struct deep_exr_writer {
    std::unique_ptr<DeepScanLineOutputFile> file;
    Box2i data;
    int next_row;
    Pointers ptrs;
};

struct deep_exr_image {
    deep_exr_window window;
    std::vector<unsigned int> counts;
    std::vector<float> samples;
};

extern "C" deep_exr_writer *deep_exr_create(const char *path, const deep_exr_window *w, char *err,
                                            int err_len) {
    return guarded(err, err_len, (deep_exr_writer *)nullptr, [&]() -> deep_exr_writer * {
        if (w->width <= 0 || w->height <= 0 || w->display_width <= 0 || w->display_height <= 0) {
            fail(err, err_len, "empty image window");
            return nullptr;
        }
        Box2i display(V2i(0, 0), V2i(w->display_width - 1, w->display_height - 1));
        Box2i data(V2i(w->origin_x, w->origin_y),
                   V2i(w->origin_x + w->width - 1, w->origin_y + w->height - 1));
        Header header(display, data);
        for (const char *name : CHANNELS) {
            header.channels().insert(name, Channel(FLOAT));
        }
        header.setType(DEEPSCANLINE);
        header.compression() = ZIPS_COMPRESSION;
        std::unique_ptr<deep_exr_writer> out(new deep_exr_writer);
        out->file.reset(new DeepScanLineOutputFile(path, header));
        out->data = data;
        out->next_row = data.min.y;
        return out.release();
    });
}

extern "C" int deep_exr_write_rows(deep_exr_writer *w, int rows, const unsigned int *counts,
                                   const float *samples, char *err, int err_len) {
    return guarded(err, err_len, 1, [&]() -> int {
        const int width = w->data.max.x - w->data.min.x + 1;
        if (rows <= 0 || w->next_row + rows - 1 > w->data.max.y) {
            fail(err, err_len, "more rows than the image has");
            return 1;
        }
        w->ptrs.point((size_t)rows * width, counts, samples);
        w->file->setFrameBuffer(frame_buffer(w->data.min.x, w->next_row, width, counts, &w->ptrs));
        w->file->writePixels(rows);
        w->next_row += rows;
        return 0;
    });
}

extern "C" int deep_exr_close(deep_exr_writer *w, char *err, int err_len) {
    std::unique_ptr<deep_exr_writer> owned(w);
    return guarded(err, err_len, 1, [&]() -> int {
        if (owned->next_row != owned->data.max.y + 1) {
            fail(err, err_len, "closed before every row was written");
            owned->file.reset();
            return 1;
        }
        owned->file.reset();
        return 0;
    });
}

extern "C" deep_exr_image *deep_exr_read(const char *path, int flatten,
                                         unsigned long long max_samples, char *err, int err_len) {
    return guarded(err, err_len, (deep_exr_image *)nullptr, [&]() -> deep_exr_image * {
        DeepScanLineInputFile file(path);
        const Header &header = file.header();
        const Box2i data = header.dataWindow();
        const Box2i display = header.displayWindow();
        const long long width = (long long)data.max.x - data.min.x + 1;
        const long long height = (long long)data.max.y - data.min.y + 1;
        if (width <= 0 || height <= 0 || (unsigned long long)(width * height) > max_samples) {
            fail(err, err_len, "data window of " + std::to_string(width) + "x" +
                                   std::to_string(height) + " pixels is empty or too large");
            return nullptr;
        }
        for (const char *name : {"A", "Z"}) {
            if (!header.channels().findChannel(name)) {
                fail(err, err_len, std::string("no ") + name + " channel");
                return nullptr;
            }
        }
        std::unique_ptr<deep_exr_image> img(new deep_exr_image);
        img->window = {data.min.x, data.min.y, (int)width, (int)height,
                       display.max.x - display.min.x + 1, display.max.y - display.min.y + 1};
        const size_t pixels = (size_t)(width * height);
        if (flatten) {
            img->counts.assign(pixels, 1);
            img->samples.assign(pixels * DEEP_EXR_FLOATS, 0.0f);
            CompositeDeepScanLine composite;
            composite.addSource(&file);
            FrameBuffer fb;
            const size_t xs = sizeof(float) * DEEP_EXR_FLOATS;
            for (int c = 0; c < 5; ++c) {
                fb.insert(CHANNELS[c],
                          Slice(FLOAT, based(img->samples.data() + c, xs, data.min.x, data.min.y, (int)width),
                                xs, xs * width));
            }
            composite.setFrameBuffer(fb);
            composite.readPixels(data.min.y, data.max.y);
            return img.release();
        }
        img->counts.assign(pixels, 0);
        // The frame buffer is set once, before the counts are read (OpenEXR forgets them when
        // it is set again); its pointer arrays are filled in place once the samples have room.
        Pointers ptrs;
        ptrs.point(pixels, img->counts.data(), nullptr);
        file.setFrameBuffer(frame_buffer(data.min.x, data.min.y, (int)width, img->counts.data(), &ptrs));
        file.readPixelSampleCounts(data.min.y, data.max.y);
        unsigned long long total = 0;
        for (unsigned int c : img->counts) {
            total += c;
        }
        if (total > max_samples) {
            fail(err, err_len, std::to_string(total) + " deep samples, more than the " +
                                   std::to_string(max_samples) + " allowed");
            return nullptr;
        }
        img->samples.assign((size_t)total * DEEP_EXR_FLOATS, 0.0f);
        ptrs.point(pixels, img->counts.data(), img->samples.data());
        file.readPixels(data.min.y, data.max.y);
        return img.release();
    });
}

extern "C" void deep_exr_image_window(const deep_exr_image *img, deep_exr_window *window) {
    *window = img->window;
}

extern "C" unsigned long long deep_exr_image_samples(const deep_exr_image *img) {
    return img->samples.size() / DEEP_EXR_FLOATS;
}

extern "C" void deep_exr_image_copy(const deep_exr_image *img, unsigned int *counts, float *samples) {
    std::memcpy(counts, img->counts.data(), img->counts.size() * sizeof(unsigned int));
    std::memcpy(samples, img->samples.data(), img->samples.size() * sizeof(float));
}

extern "C" void deep_exr_image_free(deep_exr_image *img) { delete img; }
