//! The case file as serde reads it, before any value is checked: one mirror struct per JSON
//! object of the format. None denies unknown fields: every struct keeps them in `extra`, which
//! [`super::parse`] turns into warnings, so that a newer case file still reads. An `Option` field
//! may be missing (serde reads it as `None`); `#[serde(default)]` marks the other optional ones.

use crate::ImportError;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Fields the reader does not know, by name, kept to be reported.
pub(super) type Extra = BTreeMap<String, Value>;

/// The top-level case object. `camera` and `lights` stay JSON values: their shape depends on
/// a string or a `type` field, read before the matching struct is chosen.
#[derive(Deserialize)]
pub(super) struct RawCase {
    #[serde(rename = "format")]
    _format: String,
    pub(super) name: Option<String>,
    pub(super) scene: PathBuf,
    pub(super) resolution: [u32; 2],
    pub(super) camera: Value,
    #[serde(default)]
    pub(super) lights: Vec<Value>,
    pub(super) file_lights: Option<bool>,
    pub(super) materials: Option<String>,
    pub(super) background: Option<[f32; 3]>,
    /// An index or a name: checked by the parser.
    pub(super) animation: Option<Value>,
    pub(super) frame: Option<f32>,
    pub(super) motion_blur: Option<RawMotionBlur>,
    pub(super) depth_of_field: Option<RawDepthOfField>,
    pub(super) turntable: Option<RawTurntable>,
    pub(super) subdivision: Option<String>,
    pub(super) filter: Option<String>,
    pub(super) bounces: Option<u32>,
    pub(super) reference_samples: Option<u32>,
    pub(super) tolerance: Option<RawTolerance>,
    pub(super) expect: Option<RawExpect>,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// `expect`: this project's extension marking a case that waits on features.
#[derive(Deserialize)]
pub(super) struct RawExpect {
    #[serde(default)]
    pub(super) fails_until: Vec<String>,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// An explicit `camera` object.
#[derive(Deserialize)]
pub(super) struct RawCamera {
    pub(super) eye: [f32; 3],
    pub(super) target: [f32; 3],
    pub(super) up: [f32; 3],
    pub(super) yfov_deg: Option<f32>,
    pub(super) focal_length_mm: Option<f32>,
    pub(super) sensor_height_mm: Option<f32>,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// Defines the mirror struct of one kind of case light: its own fields, then the fields every
/// kind has (`color`, optional `shadows`, the unknown ones). Field order is the order serde
/// reports missing fields in, so the common ones come last as they always have.
macro_rules! raw_light {
    ($(#[$doc:meta])* $name:ident { $($field:ident: $ty:ty,)* }) => {
        $(#[$doc])*
        #[derive(Deserialize)]
        pub(super) struct $name {
            #[serde(rename = "type")]
            _kind: String,
            $(pub(super) $field: $ty,)*
            pub(super) color: [f32; 3],
            pub(super) shadows: Option<bool>,
            #[serde(flatten)]
            pub(super) extra: Extra,
        }
    };
}

raw_light!(
    /// A `"point"` light.
    RawPoint {
        position: [f32; 3],
        power_w: f32,
    }
);

raw_light!(
    /// A `"distant"` light.
    RawDistant {
        direction: [f32; 3],
        irradiance: f32,
    }
);

raw_light!(
    /// A `"spot"` light: `blend`, or the older `inner_deg` (one of them).
    RawSpot {
        position: [f32; 3],
        direction: [f32; 3],
        power_w: f32,
        outer_deg: f32,
        blend: Option<f32>,
        inner_deg: Option<f32>,
    }
);

/// `motion_blur`.
#[derive(Deserialize)]
pub(super) struct RawMotionBlur {
    pub(super) shutter: f32,
    pub(super) position: Option<String>,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// `depth_of_field`.
#[derive(Deserialize)]
pub(super) struct RawDepthOfField {
    pub(super) fstop: f32,
    pub(super) focus_distance: f32,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// `turntable`.
#[derive(Deserialize)]
pub(super) struct RawTurntable {
    pub(super) frames: u32,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// `tolerance`.
#[derive(Deserialize)]
pub(super) struct RawTolerance {
    pub(super) flip_mean: Option<f32>,
    pub(super) psnr_db: Option<f32>,
    #[serde(flatten)]
    pub(super) extra: Extra,
}

/// Deserialises a JSON value, naming `prefix` + the JSON path of an error.
pub(super) fn from_value<T: DeserializeOwned>(
    value: Value,
    path: &Path,
    prefix: &str,
) -> Result<T, ImportError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let inner = e.path().to_string();
        let location = match (prefix.is_empty(), inner == ".") {
            (true, true) => "top level".to_string(),
            (true, false) => inner,
            (false, true) => prefix.to_string(),
            (false, false) if inner.starts_with('[') => format!("{prefix}{inner}"),
            (false, false) => format!("{prefix}.{inner}"),
        };
        ImportError::Invalid {
            path: path.to_path_buf(),
            location,
            message: e.into_inner().to_string(),
        }
    })
}
