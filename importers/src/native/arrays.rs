//! Geometry arrays: the `Elem` element types, the `Array` form (inline JSON or a slice of an
//! external little-endian buffer) and `Ctx::array`, which reads and checks buffer slices.
//! Colours ([`Vec4`]) are RGB or RGBA: inline, 3 or 4 numbers each; in a buffer, 3 `f32`
//! each unless the reference says `"components": 4`.

use super::raw::{v3, Num};
use super::{at, idx, Ctx, Res};
use glam::{Vec3, Vec4};
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;

/// An element type of a geometry array: how it looks inline in JSON and in a binary buffer.
pub(super) trait Elem: Sized + Copy {
    /// The inline JSON form of one element.
    type Json: DeserializeOwned;
    /// Bytes per element in a buffer.
    const BYTES: usize;
    /// What one element is, for messages.
    const WHAT: &'static str;
    fn from_json(j: Self::Json) -> Self;
    /// Decodes one little-endian element (of the buffer's element size); `None` if it holds
    /// a non-finite number.
    fn from_le(b: &[u8]) -> Option<Self>;
    /// Bytes per element of a buffer whose reference declares `components` per element:
    /// [`Elem::BYTES`] when it declares none; `None` when the type has no such layout.
    fn bytes_for(components: Option<u64>) -> Option<usize> {
        components.is_none().then_some(Self::BYTES)
    }
}

fn f32_le(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]])
}

impl Elem for Vec3 {
    type Json = [Num; 3];
    const BYTES: usize = 12;
    const WHAT: &'static str = "3 × f32";
    fn from_json(j: [Num; 3]) -> Vec3 {
        v3(j)
    }
    fn from_le(b: &[u8]) -> Option<Vec3> {
        let v = Vec3::new(f32_le(b, 0), f32_le(b, 1), f32_le(b, 2));
        v.is_finite().then_some(v)
    }
}

/// An inline colour: 3 (RGB, alpha 1) or 4 (RGBA) numbers.
#[derive(Debug, Clone, Copy)]
pub(super) struct ColorJson(Vec4);

impl<'de> Deserialize<'de> for ColorJson {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<Num>::deserialize(d)?;
        match v[..] {
            [r, g, b] => Ok(ColorJson(Vec4::new(r.0, g.0, b.0, 1.0))),
            [r, g, b, a] => Ok(ColorJson(Vec4::new(r.0, g.0, b.0, a.0))),
            _ => Err(de::Error::custom(format!(
                "a colour has 3 (RGB) or 4 (RGBA) components, not {}",
                v.len()
            ))),
        }
    }
}

impl Elem for Vec4 {
    type Json = ColorJson;
    const BYTES: usize = 12;
    const WHAT: &'static str = "3 or 4 × f32";
    fn from_json(j: ColorJson) -> Vec4 {
        j.0
    }
    fn from_le(b: &[u8]) -> Option<Vec4> {
        let alpha = if b.len() >= 16 { f32_le(b, 3) } else { 1.0 };
        let v = Vec4::new(f32_le(b, 0), f32_le(b, 1), f32_le(b, 2), alpha);
        v.is_finite().then_some(v)
    }
    fn bytes_for(components: Option<u64>) -> Option<usize> {
        match components {
            None | Some(3) => Some(12),
            Some(4) => Some(16),
            Some(_) => None,
        }
    }
}

impl Elem for [f32; 2] {
    type Json = [Num; 2];
    const BYTES: usize = 8;
    const WHAT: &'static str = "2 × f32";
    fn from_json(j: [Num; 2]) -> [f32; 2] {
        [j[0].0, j[1].0]
    }
    fn from_le(b: &[u8]) -> Option<[f32; 2]> {
        let v = [f32_le(b, 0), f32_le(b, 1)];
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

impl Elem for f32 {
    type Json = Num;
    const BYTES: usize = 4;
    const WHAT: &'static str = "f32";
    fn from_json(j: Num) -> f32 {
        j.0
    }
    fn from_le(b: &[u8]) -> Option<f32> {
        let v = f32_le(b, 0);
        v.is_finite().then_some(v)
    }
}

impl Elem for u32 {
    type Json = u32;
    const BYTES: usize = 4;
    const WHAT: &'static str = "u32";
    fn from_json(j: u32) -> u32 {
        j
    }
    fn from_le(b: &[u8]) -> Option<u32> {
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// A geometry array: inline JSON, or a slice of an external little-endian binary file.
#[derive(Debug, Clone)]
pub(super) enum Array<T> {
    Inline(Vec<T>),
    Buffer(BufferRef),
}

impl<T> Array<T> {
    /// How many elements the array holds (a buffer slice: its declared count), known before
    /// any buffer is read.
    pub(super) fn declared_len(&self) -> u64 {
        match self {
            Array::Inline(v) => v.len() as u64,
            Array::Buffer(r) => r.count,
        }
    }
}

/// `{"buffer": "file.bin", "byte_offset": 0, "count": N}`, and for colours optionally
/// `"components": 3 | 4`.
#[derive(Debug, Clone)]
pub(super) struct BufferRef {
    buffer: String,
    byte_offset: u64,
    count: u64,
    components: Option<u64>,
}

impl<'de, T: Elem> Deserialize<'de> for Array<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        const FIELDS: &[&str] = &["buffer", "byte_offset", "count", "components"];
        impl<'de, T: Elem> de::Visitor<'de> for V<T> {
            type Value = Array<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(
                    f,
                    "an array of elements or a buffer reference \
                     {{\"buffer\": ..., \"byte_offset\": ..., \"count\": ...}}"
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                // The hint is capped: it comes from the file.
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
                while let Some(e) = seq.next_element::<T::Json>()? {
                    out.push(T::from_json(e));
                }
                Ok(Array::Inline(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut buffer = None;
                let mut byte_offset = None;
                let mut count = None;
                let mut components = None;
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "buffer" if buffer.is_none() => buffer = Some(map.next_value::<String>()?),
                        "byte_offset" if byte_offset.is_none() => {
                            byte_offset = Some(map.next_value::<u64>()?)
                        }
                        "count" if count.is_none() => count = Some(map.next_value::<u64>()?),
                        "components" if components.is_none() => {
                            components = Some(map.next_value::<u64>()?)
                        }
                        "components" => return Err(de::Error::duplicate_field("components")),
                        "buffer" => return Err(de::Error::duplicate_field("buffer")),
                        "byte_offset" => return Err(de::Error::duplicate_field("byte_offset")),
                        "count" => return Err(de::Error::duplicate_field("count")),
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    }
                }
                Ok(Array::Buffer(BufferRef {
                    buffer: buffer.ok_or_else(|| de::Error::missing_field("buffer"))?,
                    byte_offset: byte_offset.unwrap_or(0),
                    count: count.ok_or_else(|| de::Error::missing_field("count"))?,
                    components,
                }))
            }
        }
        d.deserialize_any(V::<T>(PhantomData))
    }
}

impl Ctx {
    /// Checks vertex colours (`loc` the array's location): components not negative, alpha at
    /// most 1 (it is an opacity).
    pub(super) fn check_colors(&self, colors: &[Vec4], loc: &str) -> Res<()> {
        match colors
            .iter()
            .position(|c| c.min_element() < 0.0 || c.w > 1.0)
        {
            None => Ok(()),
            Some(i) => Err(self.err(
                idx(loc, i),
                format!(
                    "colour {} must have no negative component and an alpha of at most 1",
                    colors[i]
                ),
            )),
        }
    }

    /// Resolves an array: inline as is, or a checked slice of a cached buffer file.
    pub(super) fn array<T: Elem>(&mut self, a: Array<T>, loc: &str) -> Res<Vec<T>> {
        let r = match a {
            Array::Inline(v) => return Ok(v),
            Array::Buffer(r) => r,
        };
        if r.buffer.is_empty() {
            return Err(self.err(at(loc, "buffer"), "the buffer path must not be empty"));
        }
        let Some(size) = T::bytes_for(r.components) else {
            return Err(self.err(
                at(loc, "components"),
                format!(
                    "{} components per element is not a layout of this array ({})",
                    r.components.unwrap_or(0),
                    T::WHAT
                ),
            ));
        };
        let path = self.dir.join(&r.buffer);
        if !self.buffers.contains_key(&path) {
            let bytes = crate::files::read_bounded(&path, crate::files::Kind::Buffer)?;
            self.buffers.insert(path.clone(), bytes);
        }
        let bytes = &self.buffers[&path];
        let len = bytes.len() as u64;
        if r.byte_offset > len {
            return Err(self.err(
                at(loc, "byte_offset"),
                format!(
                    "byte_offset {} is past the end of buffer `{}` ({len} bytes)",
                    r.byte_offset, r.buffer
                ),
            ));
        }
        let available = (len - r.byte_offset) / size as u64;
        if r.count > available {
            return Err(self.err(
                at(loc, "count"),
                format!(
                    "count {} of {} elements ({} bytes each) from byte_offset {} does not fit \
                     in buffer `{}` ({len} bytes; room for {available})",
                    r.count,
                    T::WHAT,
                    size,
                    r.byte_offset,
                    r.buffer
                ),
            ));
        }
        // Both now fit in the file, so in memory.
        let start = r.byte_offset as usize;
        let end = start + r.count as usize * size;
        let mut out = Vec::with_capacity(r.count as usize);
        for (i, chunk) in bytes[start..end].chunks_exact(size).enumerate() {
            match T::from_le(chunk) {
                Some(v) => out.push(v),
                None => {
                    return Err(self.err(
                        idx(loc, i),
                        format!(
                            "element {i} read from buffer `{}` at byte {} is not finite \
                             (NaN or infinity)",
                            r.buffer,
                            start + i * size
                        ),
                    ))
                }
            }
        }
        Ok(out)
    }
}
