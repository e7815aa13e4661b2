//! Textures: images decoded once per frame into mip-map pyramids shared by every thread, and
//! the filtered lookups shaders make with footprints taken from the grid.
//!
//! Interface: a [`TextureCache`] turns each material slot's [`TextureRef`] into a [`Texture`]
//! (decoding an image the first time any slot names it in a colour space, sharing it after
//! that); [`Texture::lookup_grid`] filters it at every vertex of a grid at once (one call per
//! texture per grid: [`filter`] says how, and how the probes per lookup follow the footprint's
//! anisotropy), [`Texture::lookup`] at one point, both over footprints given by two
//! texture-space vectors, after the slot's `KHR_texture_transform` and with its wrap modes.
//! [`footprints`] computes those vectors for every vertex of a grid from differences of its
//! texture coordinates between neighbouring vertices (ds/du·du, dt/du·du and ds/dv·dv,
//! dt/dv·dv), the extent of one micropolygon; where a micropolygon is smaller than a pixel
//! (grids are diced finer than the shading rate in places, e.g. along a grazing direction) it
//! is widened to the pixel's extent, solved from the same differences of the raster positions,
//! so the hider's point samples never see texture detail finer than a pixel.
//!
//! Counting: each thread counts the lookups it makes and the trilinear probes they take;
//! [`take_lookup_counts`] hands the calling thread's counts to the renderer's statistics (as
//! shadow rays are counted), so counting shares nothing between threads.
//!
//! Memory: all textures of a frame together keep under [`TEXTURE_MEMORY_LIMIT`] bytes; a
//! texture that would pass it loses its finest levels (halving its resolution each time) with
//! a warning. Texels are stored as read (8-bit sRGB or linear, or 32-bit float for EXR) and
//! decoded to linear on lookup.

mod decode;
pub mod filter;
mod mipmap;

use std::cell::Cell;
use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat2, Vec2, Vec3, Vec4};
use reyes_scene::{Channel, ColorSpace, ImageSource, TextureRef, Wrap};

pub use decode::{
    decode, decode_texels, Decoded, DecodedFile, Texels, MAX_IMAGE_FILE_BYTES, MAX_TEXELS,
};
pub use filter::{Points, MAX_ANISOTROPY};
pub use mipmap::{linear_to_srgb, srgb_to_linear, MipMap};

thread_local! {
    /// This thread's lookups and probes since it last took them.
    static COUNTS: Cell<LookupCounts> = const { Cell::new(LookupCounts { lookups: 0, probes: 0 }) };
}

/// Texture lookups made and the trilinear probes they took.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LookupCounts {
    /// Filtered lookups (one per point and texture).
    pub lookups: u64,
    /// Trilinear probes those lookups took (each reads 4 texels of one or two levels).
    pub probes: u64,
}

/// The calling thread's lookup counts since it last took them, reset to zero.
pub fn take_lookup_counts() -> LookupCounts {
    COUNTS.with(|c| c.take())
}

/// Adds `lookups` lookups taking `probes` probes to the calling thread's counts.
fn count_lookups(lookups: u64, probes: u64) {
    COUNTS.with(|c| {
        let n = c.get();
        c.set(LookupCounts {
            lookups: n.lookups + lookups,
            probes: n.probes + probes,
        });
    });
}

/// Most bytes the textures of one frame may take together (2 GiB).
pub const TEXTURE_MEMORY_LIMIT: usize = 2 << 30;

/// A texture bound to a material slot: the shared pyramid and how the slot reads it.
#[derive(Debug, Clone)]
pub struct Texture {
    /// The image's pyramid, shared between slots and threads.
    pub map: Arc<MipMap>,
    /// Texture coordinate set read.
    pub uv_set: u32,
    /// Wrap modes along s and t.
    pub wrap: [Wrap; 2],
    /// Linear part of the texture transform (rotation · scale).
    transform: Mat2,
    /// Translation of the texture transform.
    offset: Vec2,
    /// The channel scalar slots read.
    pub channel: Channel,
}

impl Texture {
    /// The texture's linear RGBA at texture coordinate `st` over the footprint with axes `a`
    /// and `b` (in the untransformed texture coordinates).
    pub fn lookup(&self, st: Vec2, a: Vec2, b: Vec2) -> Vec4 {
        let mut out = [Vec4::ZERO];
        self.lookup_points(
            Points {
                st: &[st],
                a: &[a],
                b: &[b],
            },
            &mut out,
        );
        out[0]
    }

    /// The slot's scalar channel of a lookup.
    pub fn scalar(&self, st: Vec2, a: Vec2, b: Vec2) -> f32 {
        self.channel_of(self.lookup(st, a, b))
    }

    /// The texture's linear RGBA at every vertex of a grid, over the footprints' filter axes:
    /// one call per texture and grid, which settles the texture's own work (format, levels,
    /// wrap modes, transform) once for all its vertices.
    pub fn lookup_grid(&self, fp: &Footprints) -> Vec<Vec4> {
        let mut out = vec![Vec4::ZERO; fp.st.len()];
        self.lookup_points(fp.points(), &mut out);
        out
    }

    /// The slot's scalar channel at every vertex of a grid (see [`Texture::lookup_grid`]).
    pub fn scalar_grid(&self, fp: &Footprints) -> Vec<f32> {
        self.lookup_grid(fp)
            .into_iter()
            .map(|v| self.channel_of(v))
            .collect()
    }

    /// Filters `points` (untransformed coordinates) into `out`, counting the lookups.
    fn lookup_points(&self, points: Points, out: &mut [Vec4]) {
        let (m, offset) = (self.transform, self.offset);
        let probes = if m == Mat2::IDENTITY && offset == Vec2::ZERO {
            self.map.filtered_many(points, self.wrap, out)
        } else {
            let moved =
                |v: &[Vec2], by: Vec2| -> Vec<Vec2> { v.iter().map(|&v| by + m * v).collect() };
            let (st, a, b) = (
                moved(points.st, offset),
                moved(points.a, Vec2::ZERO),
                moved(points.b, Vec2::ZERO),
            );
            self.map.filtered_many(
                Points {
                    st: &st,
                    a: &a,
                    b: &b,
                },
                self.wrap,
                out,
            )
        };
        count_lookups(out.len() as u64, probes);
    }

    /// The slot's channel of an RGBA value.
    #[inline]
    fn channel_of(&self, v: Vec4) -> f32 {
        match self.channel {
            Channel::R => v.x,
            Channel::G => v.y,
            Channel::B => v.z,
            Channel::A => v.w,
        }
    }
}

/// The textures of a frame, or of every frame of a sequence: each image decoded once per
/// colour space.
#[derive(Debug, Default)]
pub struct TextureCache {
    maps: HashMap<(String, bool), Option<Arc<MipMap>>>,
    bytes: usize,
    /// Problems met: images that could not be read (the slot keeps its factor) or were
    /// reduced to fit the memory limit.
    pub warnings: Vec<String>,
}

/// What [`TextureCache`] needs to know of a slot besides the reference.
#[derive(Debug, Clone, Copy)]
pub struct SlotKind {
    /// Colour slots default to sRGB; data slots to linear.
    pub color: bool,
    /// The channel a scalar slot reads when the reference names none (`None`: alpha when the
    /// image has one, else red — how opacity maps are read).
    pub channel: Option<Channel>,
}

impl TextureCache {
    /// Total bytes of the textures loaded.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// Number of distinct images loaded.
    pub fn images(&self) -> usize {
        self.maps.values().flatten().count()
    }

    /// The texture a slot of material `material` reads, or `None` (with a warning naming the
    /// image and the material) when its image cannot be decoded.
    pub fn bind(&mut self, r: &TextureRef, kind: SlotKind, material: &str) -> Option<Texture> {
        let srgb = match r.color_space {
            Some(ColorSpace::Srgb) => true,
            Some(ColorSpace::Linear) => false,
            None => kind.color,
        };
        let key = (source_key(&r.image), srgb);
        let map = match self.maps.get(&key) {
            Some(m) => m.clone(),
            None => {
                let m = self.load(&r.image, srgb, material);
                self.maps.insert(key, m.clone());
                m
            }
        }?;
        let channel = r.channel.or(kind.channel).unwrap_or(if map.has_alpha {
            Channel::A
        } else {
            Channel::R
        });
        let (sin, cos) = r.rotation.sin_cos();
        // KHR_texture_transform: T · R · S, R as three.js and Blender's importer apply it.
        let rotation = Mat2::from_cols(Vec2::new(cos, -sin), Vec2::new(sin, cos));
        Some(Texture {
            map,
            uv_set: r.uv_set,
            wrap: r.wrap,
            transform: rotation * Mat2::from_diagonal(r.scale),
            offset: r.offset,
            channel,
        })
    }

    fn load(&mut self, source: &ImageSource, srgb: bool, material: &str) -> Option<Arc<MipMap>> {
        let available = TEXTURE_MEMORY_LIMIT.saturating_sub(self.bytes);
        let decoded = match decode(source, available) {
            Ok(d) => d,
            Err(e) => {
                self.warnings.push(format!(
                    "texture {source} of material `{material}`: {e}; the material's factor is \
                     used instead"
                ));
                return None;
            }
        };
        let full = decoded.file_size;
        let mut map = MipMap::new(decoded.image, srgb);
        while self.bytes + map.bytes() > TEXTURE_MEMORY_LIMIT && map.drop_finest() {}
        if map.size() != full {
            self.warnings.push(format!(
                "texture {source} of material `{material}`: reduced from {}×{} to {}×{} to keep \
                 textures under {} MiB",
                full.0,
                full.1,
                map.size().0,
                map.size().1,
                TEXTURE_MEMORY_LIMIT >> 20
            ));
        }
        self.bytes += map.bytes();
        Some(Arc::new(map))
    }
}

/// A key telling images apart: the path, or the embedded bytes' length and a hash of them, so
/// the same image read again (the next frame of a sequence reads its file again) is found.
fn source_key(source: &ImageSource) -> String {
    use std::hash::{Hash, Hasher};
    match source {
        ImageSource::File(p) => format!("file:{}", p.display()),
        ImageSource::Embedded { name, bytes } => {
            let mut h = std::collections::hash_map::DefaultHasher::new();
            bytes.hash(&mut h);
            format!("embedded:{name}:{}:{:016x}", bytes.len(), h.finish())
        }
    }
}

/// Texture coordinates of a grid with their derivatives and filter footprints.
#[derive(Debug, Clone, Default)]
pub struct Footprints {
    /// Texture coordinate per vertex.
    pub st: Vec<Vec2>,
    /// Change of the coordinate over one grid step along u (central differences inside the
    /// grid, one-sided at its edges): ds/du·du, dt/du·du.
    pub du: Vec<Vec2>,
    /// Change of the coordinate over one grid step along v: ds/dv·dv, dt/dv·dv.
    pub dv: Vec<Vec2>,
    /// The axes of the area to filter over, per vertex: the texture-space image of one pixel
    /// (ds/dx, dt/dx in `filter[0]` and ds/dy, dt/dy in `filter[1]`, solved from the grid's
    /// raster positions) where a grid step covers less than a pixel, else the grid steps `du`
    /// and `dv` themselves (so vertices shaded further apart than a pixel are filtered over
    /// their spacing).
    pub filter: [Vec<Vec2>; 2],
}

impl Footprints {
    /// The vertices as points to filter at.
    pub fn points(&self) -> Points<'_> {
        Points {
            st: &self.st,
            a: &self.filter[0],
            b: &self.filter[1],
        }
    }
}

/// Central differences of `x` along u and v at every vertex of an `nu` × `nv` grid.
fn differences<T>(x: &[T], nu: usize, nv: usize) -> (Vec<T>, Vec<T>)
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Div<f32, Output = T>,
{
    let w = nu + 1;
    let mut du = Vec::with_capacity(x.len());
    let mut dv = Vec::with_capacity(x.len());
    for j in 0..=nv {
        for i in 0..=nu {
            let (i0, i1) = (i.saturating_sub(1), (i + 1).min(nu));
            let (j0, j1) = (j.saturating_sub(1), (j + 1).min(nv));
            let steps = |a: usize, b: usize| (b - a).max(1) as f32;
            du.push((x[j * w + i1] - x[j * w + i0]) / steps(i0, i1));
            dv.push((x[j1 * w + i] - x[j0 * w + i]) / steps(j0, j1));
        }
    }
    (du, dv)
}

/// The footprints of texture coordinates `st` on an `nu` × `nv` grid whose vertices are at
/// `raster` (x, y in pixels, and depth; empty when unknown, and then the grid steps are the
/// footprints).
pub fn footprints(st: Vec<Vec2>, nu: usize, nv: usize, raster: &[Vec3]) -> Footprints {
    let (du, dv) = differences(&st, nu, nv);
    let filter = if raster.len() == st.len() {
        let xy: Vec<Vec2> = raster.iter().map(|r| r.truncate()).collect();
        let (ru, rv) = differences(&xy, nu, nv);
        let mut filter = [Vec::with_capacity(st.len()), Vec::with_capacity(st.len())];
        for i in 0..st.len() {
            let (a, b, ru, rv) = (du[i], dv[i], ru[i], rv[i]);
            // Pixels covered by one grid step: below 1, filter over a pixel instead.
            let det = ru.x * rv.y - rv.x * ru.y;
            let [fa, fb] = if det.abs() < 1.0 && det.abs() > 1e-12 {
                let dx = (a * rv.y - b * ru.y) / det;
                let dy = (b * ru.x - a * rv.x) / det;
                [dx, dy]
            } else {
                [a, b]
            };
            filter[0].push(fa);
            filter[1].push(fb);
        }
        filter
    } else {
        [du.clone(), dv.clone()]
    };
    Footprints { st, du, dv, filter }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprints_are_one_grid_step() {
        // A 4×2 grid with s = u/2 and t = 3v: steps of 1/8 along u and 3/2 along v.
        let (nu, nv) = (4, 2);
        let st: Vec<Vec2> = (0..=nv)
            .flat_map(|j| {
                (0..=nu).map(move |i| Vec2::new(i as f32 / nu as f32 / 2.0, 3.0 * j as f32 / 2.0))
            })
            .collect();
        let f = footprints(st.clone(), nu, nv, &[]);
        for i in 0..st.len() {
            let (a, b) = (f.du[i], f.dv[i]);
            assert!((a - Vec2::new(0.125, 0.0)).length() < 1e-6, "{a}");
            assert!((b - Vec2::new(0.0, 1.5)).length() < 1e-6, "{b}");
            assert_eq!((a, b), (f.filter[0][i], f.filter[1][i]));
        }
        // Steps of 0.25 pixel along u and 2 along v: the footprint along x widens to a whole
        // pixel (4 steps: s changes by 0.5), along y it stays the step (t changes by 1.5 per
        // 2 pixels).
        let raster: Vec<Vec3> = (0..=nv)
            .flat_map(|j| (0..=nu).map(move |i| Vec3::new(0.25 * i as f32, 2.0 * j as f32, 5.0)))
            .collect();
        let f = footprints(st.clone(), nu, nv, &raster);
        for (dx, dy) in f.filter[0].iter().zip(&f.filter[1]) {
            assert!((*dx - Vec2::new(0.5, 0.0)).length() < 1e-5, "{dx}");
            assert!((*dy - Vec2::new(0.0, 0.75)).length() < 1e-5, "{dy}");
        }
        // Steps of 2 pixels each way: the grid steps are the footprint.
        let raster: Vec<Vec3> = raster
            .iter()
            .map(|r| Vec3::new(r.x * 8.0, r.y, r.z))
            .collect();
        let f = footprints(st, nu, nv, &raster);
        assert_eq!([f.filter[0][7], f.filter[1][7]], [f.du[7], f.dv[7]]);
    }

    #[test]
    fn missing_images_warn_with_the_file_and_material_and_bind_nothing() {
        let mut cache = TextureCache::default();
        let r = TextureRef::new(ImageSource::File("/nonexistent/tex.png".into()));
        let kind = SlotKind {
            color: true,
            channel: None,
        };
        assert!(cache.bind(&r, kind, "wood").is_none());
        assert_eq!(cache.warnings.len(), 1);
        let w = &cache.warnings[0];
        assert!(
            w.contains("/nonexistent/tex.png") && w.contains("wood"),
            "{w}"
        );
        // Garbage bytes are a warning too, not a panic.
        let junk = TextureRef::new(ImageSource::Embedded {
            name: "images[0]".into(),
            bytes: Arc::from(&b"\x89PNG\r\n\x1a\nnot really"[..]),
        });
        assert!(cache.bind(&junk, kind, "wood").is_none());
        assert_eq!(cache.warnings.len(), 2);
    }

    #[test]
    fn texture_transform_offsets_scales_and_rotates() {
        let img = Decoded {
            width: 2,
            height: 2,
            texels: Texels::Floats(vec![
                [1.0, 0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 1.0],
                [0.0, 0.0, 1.0, 1.0],
                [1.0, 1.0, 1.0, 1.0],
            ]),
            has_alpha: false,
        };
        let mut cache = TextureCache::default();
        cache.maps.insert(
            ("file:x".into(), false),
            Some(Arc::new(MipMap::new(img, false))),
        );
        let mut r = TextureRef::new(ImageSource::File("x".into()));
        r.wrap = [Wrap::Clamp; 2];
        let kind = SlotKind {
            color: false,
            channel: None,
        };
        let at = |r: &TextureRef, st: Vec2| {
            let mut c = TextureCache {
                maps: cache.maps.clone(),
                ..Default::default()
            };
            let t = c.bind(r, kind, "m").unwrap();
            t.lookup(st, Vec2::new(1e-3, 0.0), Vec2::new(0.0, 1e-3))
                .truncate()
        };
        let texel = |i: f32, j: f32| Vec2::new((i + 0.5) / 2.0, (j + 0.5) / 2.0);
        assert_eq!(at(&r, texel(1.0, 0.0)), glam::Vec3::new(0.0, 1.0, 0.0));
        // Offset by half the image: the top-left texel's coordinate reads the bottom-right.
        r.offset = Vec2::splat(0.5);
        assert_eq!(at(&r, texel(0.0, 0.0)), glam::Vec3::ONE);
        // Scale 3 about the origin: texel (0, 0)'s centre (¼, ¼) reads (¾, ¾), texel (1, 1).
        r.offset = Vec2::ZERO;
        r.scale = Vec2::splat(3.0);
        assert_eq!(at(&r, texel(0.0, 0.0)), glam::Vec3::ONE);
        // Rotation by 90°: (s, t) → (t, −s) (three.js's convention): (¾, ¼) reads (¼, −¾),
        // which clamps to the top row's first texel (red); unrotated it would read texel (1, 0).
        r.scale = Vec2::ONE;
        r.rotation = std::f32::consts::FRAC_PI_2;
        let rotated = at(&r, Vec2::new(0.75, 0.25));
        assert!((rotated - glam::Vec3::X).length() < 1e-5, "{rotated}");
    }
}
