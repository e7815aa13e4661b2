//! The first pass: the serde mirror of the file. `Num` and `Splat` are the number forms it
//! accepts, and the `Raw*` structs mirror the JSON objects field for field.

use super::arrays::Array;
use crate::scene::Basis;
use glam::Vec3;
use serde::de::{self, DeserializeOwned, Deserializer, IntoDeserializer, SeqAccess};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;

// ---------------------------------------------------------------------------------------------
// Deserialisation helpers
// ---------------------------------------------------------------------------------------------

/// A finite number that fits an `f32`; anything else is an error at its own JSON path.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Num(pub(super) f32);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        let f = v as f32;
        if f.is_finite() {
            Ok(Num(f))
        } else {
            Err(de::Error::custom(format!(
                "the number {v:e} is not finite in 32-bit floating point"
            )))
        }
    }
}

pub(super) fn v3(a: [Num; 3]) -> Vec3 {
    Vec3::new(a[0].0, a[1].0, a[2].0)
}

/// Either one value (meaning it repeated `N` times) or an array of exactly `N`; used for
/// `pixel_samples`, filter `width` and `opacity`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Splat<T, const N: usize>(pub(super) [T; N]);

impl<'de, T, const N: usize> Deserialize<'de> for Splat<T, N>
where
    T: DeserializeOwned + Copy + Default,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: DeserializeOwned + Copy + Default, const N: usize> de::Visitor<'de> for V<T, N> {
            type Value = Splat<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a number or an array of {N} numbers")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                let t = T::deserialize(v.into_deserializer())
                    .map_err(|e: de::value::Error| E::custom(e))?;
                Ok(Splat([t; N]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [T::default(); N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(N + 1, &self));
                }
                Ok(Splat(out))
            }
        }
        d.deserialize_any(V::<T, N>(PhantomData))
    }
}

// ---------------------------------------------------------------------------------------------
// The raw mirror of the file
// ---------------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    #[allow(dead_code)] // checked by `check_format`
    pub(super) format: String,
    #[serde(default)]
    pub(super) options: Option<RawOptions>,
    #[serde(default)]
    pub(super) camera: Option<RawCamera>,
    #[serde(default)]
    pub(super) lights: Vec<RawLight>,
    #[serde(default)]
    pub(super) materials: Vec<RawMaterial>,
    #[serde(default)]
    pub(super) objects: Vec<RawObject>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOptions {
    pub(super) resolution: Option<[u32; 2]>,
    pub(super) pixel_samples: Option<Splat<u32, 2>>,
    pub(super) shading_rate: Option<Num>,
    pub(super) motion_factor: Option<Num>,
    pub(super) time_intervals: Option<u32>,
    pub(super) bucket_size: Option<u32>,
    pub(super) max_grid_size: Option<u32>,
    pub(super) eye_split_limit: Option<u32>,
    pub(super) pixel_filter: Option<RawFilter>,
    pub(super) shading_interpolation: Option<RawInterpolation>,
    pub(super) background: Option<[Num; 3]>,
    pub(super) seed: Option<u32>,
    pub(super) light_samples: Option<u32>,
    pub(super) opacity_threshold: Option<Num>,
    pub(super) crop_window: Option<[serde_json::Number; 4]>,
    pub(super) outputs: Option<Vec<RawOutput>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFilter {
    #[serde(rename = "type")]
    pub(super) kind: Option<RawFilterKind>,
    pub(super) width: Option<Splat<Num, 2>>,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawFilterKind {
    #[serde(rename = "box")]
    Box,
    #[serde(rename = "triangle")]
    Triangle,
    #[serde(rename = "gaussian")]
    Gaussian,
    #[serde(rename = "catmull-rom")]
    CatmullRom,
    #[serde(rename = "mitchell")]
    Mitchell,
    #[serde(rename = "blackman-harris")]
    BlackmanHarris,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawInterpolation {
    #[serde(rename = "smooth")]
    Smooth,
    #[serde(rename = "constant")]
    Constant,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOutput {
    pub(super) path: String,
    #[serde(default)]
    pub(super) aovs: Vec<String>,
    #[serde(default)]
    pub(super) half_float: bool,
    #[serde(default)]
    pub(super) compression: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    #[serde(rename = "type")]
    pub(super) kind: Option<RawCameraKind>,
    pub(super) yfov_deg: Option<Num>,
    pub(super) focal_length_mm: Option<Num>,
    pub(super) film_back_mm: Option<[Num; 2]>,
    pub(super) ymag: Option<Num>,
    pub(super) near: Option<Num>,
    pub(super) far: Option<Num>,
    pub(super) look_at: Option<RawLookAt>,
    pub(super) transform: Option<RawTransform>,
    pub(super) transform_samples: Option<Vec<RawTransform>>,
    pub(super) fstop: Option<Num>,
    pub(super) focus_distance: Option<Num>,
    pub(super) shutter: Option<[Num; 2]>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
pub(super) enum RawCameraKind {
    #[serde(rename = "perspective")]
    Perspective,
    #[serde(rename = "orthographic")]
    Orthographic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLookAt {
    pub(super) eye: [Num; 3],
    pub(super) target: [Num; 3],
    pub(super) up: Option<[Num; 3]>,
}

/// A transform, or (with `time`) one entry of `transform_samples`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTransform {
    pub(super) time: Option<Num>,
    pub(super) matrix: Option<[Num; 16]>,
    pub(super) translation: Option<[Num; 3]>,
    pub(super) rotation: Option<[Num; 4]>,
    pub(super) rotate_deg: Option<RawAxisAngle>,
    pub(super) scale: Option<[Num; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAxisAngle {
    pub(super) axis: [Num; 3],
    pub(super) angle: Num,
}

/// Every light type's fields; which belong to which type is checked after parsing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    #[serde(rename = "type")]
    pub(super) kind: RawLightKind,
    pub(super) position: Option<[Num; 3]>,
    pub(super) direction: Option<[Num; 3]>,
    pub(super) power_w: Option<Num>,
    pub(super) irradiance: Option<Num>,
    pub(super) outer_deg: Option<Num>,
    pub(super) blend: Option<Num>,
    pub(super) inner_deg: Option<Num>,
    pub(super) color: Option<[Num; 3]>,
    pub(super) radius: Option<Num>,
    pub(super) shadows: Option<bool>,
    pub(super) transform: Option<RawTransform>,
    pub(super) width: Option<Num>,
    pub(super) height: Option<Num>,
    pub(super) strength: Option<Num>,
    pub(super) texture: Option<String>,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawLightKind {
    #[serde(rename = "point")]
    Point,
    #[serde(rename = "spot")]
    Spot,
    #[serde(rename = "distant")]
    Distant,
    #[serde(rename = "sphere")]
    Sphere,
    #[serde(rename = "rect")]
    Rect,
    #[serde(rename = "disk")]
    Disk,
    #[serde(rename = "dome")]
    Dome,
}

/// Every material type's fields; which belong to which type is checked after parsing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) kind: RawMaterialKind,
    pub(super) color: Option<[Num; 3]>,
    pub(super) specular_color: Option<[Num; 3]>,
    pub(super) kd: Option<Num>,
    pub(super) ks: Option<Num>,
    pub(super) roughness: Option<Num>,
    pub(super) base_color: Option<[Num; 3]>,
    pub(super) metallic: Option<Num>,
    pub(super) emissive: Option<[Num; 3]>,
    pub(super) opacity: Option<Splat<Num, 3>>,
    pub(super) double_sided: Option<bool>,
    pub(super) alpha_mode: Option<RawAlphaMode>,
    pub(super) alpha_cutoff: Option<Num>,
    pub(super) color_texture: Option<RawTexture>,
    pub(super) base_color_texture: Option<RawTexture>,
    pub(super) metallic_roughness_texture: Option<RawTexture>,
    pub(super) metallic_texture: Option<RawTexture>,
    pub(super) roughness_texture: Option<RawTexture>,
    pub(super) normal_texture: Option<RawTexture>,
    pub(super) normal_scale: Option<Num>,
    pub(super) occlusion_texture: Option<RawTexture>,
    pub(super) occlusion_strength: Option<Num>,
    pub(super) emissive_texture: Option<RawTexture>,
    pub(super) emissive_strength: Option<Num>,
    pub(super) opacity_texture: Option<RawTexture>,
    pub(super) displacement: Option<RawDisplacement>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDisplacement {
    pub(super) amount: Option<Num>,
    pub(super) texture: Option<RawTexture>,
    pub(super) scale: Option<Num>,
    pub(super) offset: Option<Num>,
    pub(super) bound: Option<Num>,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawAlphaMode {
    #[serde(rename = "opaque")]
    Opaque,
    #[serde(rename = "mask")]
    Mask,
    #[serde(rename = "blend")]
    Blend,
}

/// A texture reference (docs/scene-format.md, "Texture references").
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTexture {
    pub(super) path: String,
    pub(super) uv_set: Option<u32>,
    pub(super) wrap_s: Option<RawWrap>,
    pub(super) wrap_t: Option<RawWrap>,
    pub(super) offset: Option<[Num; 2]>,
    pub(super) rotation: Option<Num>,
    pub(super) scale: Option<[Num; 2]>,
    pub(super) channel: Option<RawChannel>,
    pub(super) color_space: Option<RawColorSpace>,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawWrap {
    #[serde(rename = "repeat")]
    Repeat,
    #[serde(rename = "clamp")]
    Clamp,
    #[serde(rename = "mirror")]
    Mirror,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawChannel {
    #[serde(rename = "r")]
    R,
    #[serde(rename = "g")]
    G,
    #[serde(rename = "b")]
    B,
    #[serde(rename = "a")]
    A,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawColorSpace {
    #[serde(rename = "srgb")]
    Srgb,
    #[serde(rename = "linear")]
    Linear,
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawMaterialKind {
    #[serde(rename = "constant")]
    Constant,
    #[serde(rename = "matte")]
    Matte,
    #[serde(rename = "plastic")]
    Plastic,
    #[serde(rename = "metallic_roughness")]
    MetallicRoughness,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObject {
    pub(super) name: Option<String>,
    pub(super) material: Option<String>,
    pub(super) transform: Option<RawTransform>,
    pub(super) transform_samples: Option<Vec<RawTransform>>,
    pub(super) include: Option<String>,
    pub(super) primitive: Option<RawPrimitive>,
}

/// Every primitive type's fields; which belong to which type is checked after parsing (an
/// internally tagged enum would lose the JSON path of errors inside it).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPrimitive {
    #[serde(rename = "type")]
    pub(super) kind: RawPrimitiveKind,
    pub(super) basis: Option<RawBasis>,
    pub(super) u_basis: Option<RawBasis>,
    pub(super) v_basis: Option<RawBasis>,
    pub(super) nu: Option<u32>,
    pub(super) nv: Option<u32>,
    pub(super) u_wrap: Option<bool>,
    pub(super) v_wrap: Option<bool>,
    pub(super) points: Option<Array<Vec3>>,
    pub(super) face_vertex_counts: Option<Array<u32>>,
    pub(super) face_vertex_indices: Option<Array<u32>>,
    pub(super) normals: Option<Array<Vec3>>,
    pub(super) st: Option<Array<[f32; 2]>>,
    pub(super) st_indices: Option<Array<u32>>,
    pub(super) crease_indices: Option<Array<u32>>,
    pub(super) crease_lengths: Option<Array<u32>>,
    pub(super) crease_sharpnesses: Option<Array<f32>>,
    pub(super) corner_indices: Option<Array<u32>>,
    pub(super) corner_sharpnesses: Option<Array<f32>>,
    pub(super) hole_indices: Option<Array<u32>>,
    pub(super) interpolate_boundary: Option<String>,
    pub(super) face_varying_linear_interpolation: Option<String>,
    pub(super) colors: Option<Array<glam::Vec4>>,
    pub(super) color_indices: Option<Array<u32>>,
    pub(super) path: Option<String>,
    pub(super) point_samples: Option<Vec<RawPointSample>>,
}

/// One entry of a primitive's `point_samples`: its points (and normals) at `time`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPointSample {
    pub(super) time: Num,
    pub(super) points: Array<Vec3>,
    pub(super) normals: Option<Array<Vec3>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
pub(super) enum RawPrimitiveKind {
    #[serde(rename = "bicubic_patches")]
    BicubicPatches,
    #[serde(rename = "bicubic_patch_mesh")]
    BicubicPatchMesh,
    #[serde(rename = "bilinear_patches")]
    BilinearPatches,
    #[serde(rename = "polygon_mesh")]
    PolygonMesh,
    #[serde(rename = "patch_file")]
    PatchFile,
    #[serde(rename = "subdivision_mesh")]
    SubdivisionMesh,
}

impl RawPrimitiveKind {
    pub(super) fn name(self) -> &'static str {
        match self {
            RawPrimitiveKind::BicubicPatches => "bicubic_patches",
            RawPrimitiveKind::BicubicPatchMesh => "bicubic_patch_mesh",
            RawPrimitiveKind::BilinearPatches => "bilinear_patches",
            RawPrimitiveKind::PolygonMesh => "polygon_mesh",
            RawPrimitiveKind::PatchFile => "patch_file",
            RawPrimitiveKind::SubdivisionMesh => "subdivision_mesh",
        }
    }
}

#[derive(Deserialize, Clone, Copy)]
pub(super) enum RawBasis {
    #[serde(rename = "bezier")]
    Bezier,
    #[serde(rename = "b-spline")]
    BSpline,
    #[serde(rename = "catmull-rom")]
    CatmullRom,
    #[serde(rename = "hermite")]
    Hermite,
    #[serde(rename = "power")]
    Power,
}

impl From<RawBasis> for Basis {
    fn from(b: RawBasis) -> Basis {
        match b {
            RawBasis::Bezier => Basis::Bezier,
            RawBasis::BSpline => Basis::BSpline,
            RawBasis::CatmullRom => Basis::CatmullRom,
            RawBasis::Hermite => Basis::Hermite,
            RawBasis::Power => Basis::Power,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn num_rejects_overflow() {
        let e = serde_json::from_str::<Num>("1e39").unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        assert_eq!(serde_json::from_str::<Num>("2").unwrap(), Num(2.0));
    }

    #[test]
    fn splat_forms() {
        let s: Splat<u32, 2> = serde_json::from_str("3").unwrap();
        assert_eq!(s.0, [3, 3]);
        let s: Splat<u32, 2> = serde_json::from_str("[2, 5]").unwrap();
        assert_eq!(s.0, [2, 5]);
        assert!(serde_json::from_str::<Splat<u32, 2>>("[2]").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("[2, 3, 4]").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("-1").is_err());
        assert!(serde_json::from_str::<Splat<u32, 2>>("1.5").is_err());
        let s: Splat<Num, 3> = serde_json::from_str("0.5").unwrap();
        assert_eq!(s.0, [Num(0.5); 3]);
    }
}
