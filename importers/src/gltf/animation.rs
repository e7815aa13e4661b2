//! Animation: the requested times (or those a shutter needs), reading and checking the
//! channels' samplers, and sampling them (STEP, LINEAR with slerp for rotations,
//! CUBICSPLINE).

use glam::Quat;
use gltf::accessor::{DataType, Dimensions};

use super::{AnimationChoice, Reader};
use crate::motion;
use crate::ImportError;

impl Reader<'_> {
    /// The requested times, sorted and without repeats; `[0]` when none are given.
    pub(super) fn requested_times(&self, times: &[f32]) -> Result<Vec<f32>, ImportError> {
        if let Some(t) = times.iter().find(|t| !t.is_finite()) {
            return Err(self.invalid(
                "options.times",
                format!("the requested time {t} is not finite"),
            ));
        }
        let mut sorted = if times.is_empty() {
            vec![0.0]
        } else {
            times.to_vec()
        };
        sorted.sort_by(f32::total_cmp);
        sorted.dedup();
        Ok(sorted)
    }

    /// The times at which to sample what `tracks` drive over `shutter`
    /// ([`motion::shutter_times`]): its ends, the tracks' key times inside it, and eighths of
    /// it when a rotation track among them changes inside it. The scene's nodes are sampled at
    /// those of the tracks that move nodes, a deforming mesh at those that change its shape. A
    /// shutter that is not finite or closes before it opens is an error.
    pub(super) fn shutter_times<'t>(
        &self,
        shutter: [f32; 2],
        tracks: impl Iterator<Item = &'t Track> + Clone,
    ) -> Result<Vec<f32>, ImportError> {
        motion::check_shutter(shutter, self.path, "options.shutter")?;
        let [open, close] = shutter;
        let keys = tracks.clone().flat_map(|t| t.curve.times.iter().copied());
        let turning = tracks.clone().any(|t| {
            let times = &t.curve.times;
            t.curve.path == AnimatedPath::Rotation
                && times.len() > 1
                && times[0] < close
                && times[times.len() - 1] > open
        });
        let step = turning.then_some(motion::MAX_TURNING_STEP);
        Ok(motion::shutter_times(shutter, keys, step))
    }

    /// The indices of the animations `choice` plays (see
    /// [`GltfFile::played_animations`](super::GltfFile::played_animations)).
    pub(super) fn played(
        &self,
        document: &gltf::Document,
        choice: Option<&AnimationChoice>,
    ) -> Result<Vec<usize>, ImportError> {
        let names: Vec<String> = document
            .animations()
            .map(|a| {
                a.name()
                    .map_or_else(|| format!("animation{}", a.index()), str::to_string)
            })
            .collect();
        let missing = |location: String, what: String| {
            self.invalid(
                location,
                format!("{what} was asked for but the file has {names:?}"),
            )
        };
        match choice {
            None => Ok((!names.is_empty()).then_some(0).into_iter().collect()),
            Some(AnimationChoice::All) => Ok((0..names.len()).collect()),
            Some(AnimationChoice::Index(i)) if *i < names.len() => Ok(vec![*i]),
            Some(AnimationChoice::Index(i)) => Err(missing(
                format!("animations[{i}]"),
                format!("animation {i}"),
            )),
            Some(AnimationChoice::Name(name)) => match names.iter().position(|n| n == name) {
                Some(i) => Ok(vec![i]),
                None => Err(missing("animations".into(), format!("animation `{name}`"))),
            },
        }
    }

    /// The tracks of the animations `played` (indices from [`Reader::played`]), in order.
    pub(super) fn read_tracks(
        &mut self,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        played: &[usize],
    ) -> Result<Vec<Track>, ImportError> {
        let mut tracks = Vec::new();
        for animation in document.animations() {
            if played.contains(&animation.index()) {
                tracks.extend(self.read_animation(&animation, buffers)?);
            }
        }
        Ok(tracks)
    }

    /// The channels of one animation, each with its sampler's keys read and checked.
    pub(super) fn read_animation(
        &mut self,
        animation: &gltf::Animation,
        buffers: &[gltf::buffer::Data],
    ) -> Result<Vec<Track>, ImportError> {
        let mut tracks = Vec::new();
        for channel in animation.channels() {
            let node = channel.target().node();
            let here = format!(
                "animations[{}].samplers[{}]",
                animation.index(),
                channel.sampler().index()
            );
            let curve = self.read_sampler(&channel, buffers, &here)?;
            if matches!(node.transform(), gltf::scene::Transform::Matrix { .. })
                && curve.path != AnimatedPath::Weights
            {
                self.warnings.push(format!(
                    "animations[{}].channels[{}]: node {} has a matrix, which cannot be \
                     animated; the channel is ignored",
                    animation.index(),
                    channel.index(),
                    node.index()
                ));
                continue;
            }
            tracks.push(Track {
                node: node.index(),
                curve,
            });
        }
        Ok(tracks)
    }

    /// One channel's sampler: its input times (finite, non-decreasing) and output values
    /// (one per key, three for CUBICSPLINE: in-tangent, value, out-tangent).
    fn read_sampler(
        &self,
        channel: &gltf::animation::Channel,
        buffers: &[gltf::buffer::Data],
        here: &str,
    ) -> Result<Curve, ImportError> {
        use gltf::animation::util::ReadOutputs;
        use gltf::animation::{Interpolation, Property};
        let sampler = channel.sampler();
        let interpolation = match sampler.interpolation() {
            Interpolation::Step => Interp::Step,
            Interpolation::Linear => Interp::Linear,
            Interpolation::CubicSpline => Interp::CubicSpline,
        };
        let path = match channel.target().property() {
            Property::Translation => AnimatedPath::Translation,
            Property::Rotation => AnimatedPath::Rotation,
            Property::Scale => AnimatedPath::Scale,
            Property::MorphTargetWeights => AnimatedPath::Weights,
        };
        let ints = [
            DataType::F32,
            DataType::I8,
            DataType::U8,
            DataType::I16,
            DataType::U16,
        ];
        let (dimensions, types): (Dimensions, &[DataType]) = match path {
            AnimatedPath::Translation | AnimatedPath::Scale => (Dimensions::Vec3, &[DataType::F32]),
            AnimatedPath::Rotation => (Dimensions::Vec4, &ints),
            AnimatedPath::Weights => (Dimensions::Scalar, &ints),
        };
        let input = sampler.input();
        let output = sampler.output();
        self.check_accessor(
            &input,
            &format!("{here}.input"),
            Dimensions::Scalar,
            &[DataType::F32],
            None,
        )?;
        self.check_accessor(&output, &format!("{here}.output"), dimensions, types, None)?;
        let reader = channel.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let out_of_range = |what: &str, accessor: &gltf::Accessor| {
            self.invalid(
                format!("{here}.{what} (accessors[{}])", accessor.index()),
                "the accessor reaches past the end of its buffer view or buffer",
            )
        };
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| out_of_range("input", &input))?
            .collect();
        if times.len() != input.count() {
            return Err(out_of_range("input", &input));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(self.invalid(here, format!("input time {k} is not finite: {}", times[k])));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
            return Err(self.invalid(
                here,
                format!(
                    "the input times decrease: key {} is at {} s, after key {k} at {} s",
                    k + 1,
                    times[k + 1],
                    times[k]
                ),
            ));
        }
        let values: Vec<f32> = match reader
            .read_outputs()
            .ok_or_else(|| out_of_range("output", &output))?
        {
            ReadOutputs::Translations(it) | ReadOutputs::Scales(it) => it.flatten().collect(),
            ReadOutputs::Rotations(it) => it.into_f32().flatten().collect(),
            ReadOutputs::MorphTargetWeights(it) => it.into_f32().collect(),
        };
        let per_element = match path {
            AnimatedPath::Translation | AnimatedPath::Scale => 3,
            AnimatedPath::Rotation => 4,
            AnimatedPath::Weights => 1,
        };
        if values.len() != output.count() * per_element {
            return Err(out_of_range("output", &output));
        }
        let per_key = if interpolation == Interp::CubicSpline {
            3
        } else {
            1
        };
        let keys = times.len();
        let width = match path {
            AnimatedPath::Weights => {
                let targets = channel
                    .target()
                    .node()
                    .mesh()
                    .and_then(|m| m.primitives().next())
                    .map(|p| p.morph_targets().len());
                match targets {
                    Some(n) if n > 0 => n,
                    _ => (output.count() / (keys * per_key)).max(1),
                }
            }
            _ => per_element,
        };
        let elements_per_key = per_key * width / per_element;
        if output.count() != keys * elements_per_key {
            return Err(self.invalid(
                here,
                format!(
                    "the output has {} elements but {keys} {:?} keys need {}",
                    output.count(),
                    interpolation,
                    keys * elements_per_key
                ),
            ));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.invalid(here, "an output value is not finite"));
        }
        Ok(Curve {
            interpolation,
            path,
            times,
            values,
            width,
        })
    }
}

/// How a sampler interpolates between its keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Interp {
    Step,
    Linear,
    CubicSpline,
}

/// The node property an animation channel drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum AnimatedPath {
    Translation,
    Rotation,
    Scale,
    Weights,
}

/// An animation channel: the node it drives and its keys.
pub(super) struct Track {
    pub(super) node: usize,
    pub(super) curve: Curve,
}

/// A sampler's keys: `times`, and `width` floats per output element in `values` (one element
/// per key, three for CUBICSPLINE: in-tangent, value, out-tangent).
pub(super) struct Curve {
    interpolation: Interp,
    pub(super) path: AnimatedPath,
    pub(super) times: Vec<f32>,
    values: Vec<f32>,
    width: usize,
}

impl Curve {
    /// Output element `e`.
    fn element(&self, e: usize) -> &[f32] {
        &self.values[e * self.width..(e + 1) * self.width]
    }

    /// The value of key `k` (the middle element of a CUBICSPLINE key).
    fn key(&self, k: usize) -> &[f32] {
        match self.interpolation {
            Interp::CubicSpline => self.element(3 * k + 1),
            _ => self.element(k),
        }
    }

    /// The value at time `t`: the first key's before it, the last key's after the end, else
    /// interpolated; rotations are normalised.
    pub(super) fn sample(&self, t: f32) -> Vec<f32> {
        let times = &self.times;
        let n = times.len();
        let mut out: Vec<f32> = if t <= times[0] {
            self.key(0).to_vec()
        } else if t >= times[n - 1] {
            self.key(n - 1).to_vec()
        } else {
            // times[k] <= t < times[k + 1], so the interval is not empty.
            let k = times.partition_point(|&x| x <= t) - 1;
            let dt = times[k + 1] - times[k];
            let s = (t - times[k]) / dt;
            match self.interpolation {
                Interp::Step => self.key(k).to_vec(),
                Interp::Linear if self.path == AnimatedPath::Rotation => {
                    let a = Quat::from_slice(self.key(k));
                    let b = Quat::from_slice(self.key(k + 1));
                    slerp(a, b, s).to_array().to_vec()
                }
                Interp::Linear => self
                    .key(k)
                    .iter()
                    .zip(self.key(k + 1))
                    .map(|(a, b)| a + (b - a) * s)
                    .collect(),
                Interp::CubicSpline => {
                    // The glTF specification's Hermite spline: value v, out-tangent b of key k,
                    // in-tangent a and value of key k + 1, tangents scaled by the interval.
                    let (s2, s3) = (s * s, s * s * s);
                    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                    let h10 = s3 - 2.0 * s2 + s;
                    let h01 = -2.0 * s3 + 3.0 * s2;
                    let h11 = s3 - s2;
                    let v0 = self.element(3 * k + 1);
                    let b0 = self.element(3 * k + 2);
                    let a1 = self.element(3 * (k + 1));
                    let v1 = self.element(3 * (k + 1) + 1);
                    (0..self.width)
                        .map(|i| h00 * v0[i] + h10 * dt * b0[i] + h01 * v1[i] + h11 * dt * a1[i])
                        .collect()
                }
            }
        };
        if self.path == AnimatedPath::Rotation {
            let q = Quat::from_slice(&out);
            out = q.try_normalize_quat().to_array().to_vec();
        }
        out
    }
}

/// Normalisation that keeps a degenerate quaternion as the identity.
pub(super) trait TryNormalizeQuat {
    fn try_normalize_quat(self) -> Quat;
}

impl TryNormalizeQuat for Quat {
    fn try_normalize_quat(self) -> Quat {
        let len = self.length();
        if len > 1e-12 && len.is_finite() {
            self / len
        } else {
            Quat::IDENTITY
        }
    }
}

/// Spherical linear interpolation along the shorter arc, normalised.
fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let (a, mut b) = (a.try_normalize_quat(), b.try_normalize_quat());
    let mut d = a.dot(b);
    if d < 0.0 {
        b = -b;
        d = -d;
    }
    if d > 0.9995 {
        return (a + (b - a) * s).try_normalize_quat();
    }
    let theta = d.min(1.0).acos();
    let sin = theta.sin();
    (a * (((1.0 - s) * theta).sin() / sin) + b * ((s * theta).sin() / sin)).try_normalize_quat()
}
