//! Shape deformation at the first requested time: morph target weights and offsets, and
//! skinning (joint matrices and per-vertex blends).

use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};

use super::animation::{AnimatedPath, Track};
use super::nodes::local_matrix;
use super::Reader;
use crate::ImportError;

/// How a primitive's shape is deformed at the first requested time.
pub(super) struct Deform {
    /// Morph target weights (missing ones are 0).
    pub(super) weights: Vec<f32>,
    /// The skin's joint matrices, for a skinned mesh.
    pub(super) joints: Option<Vec<Mat4>>,
    /// The mesh node's world matrix, for skinned vertices without weights.
    pub(super) rest: Mat4,
}

/// Weighted morph target offsets per vertex; empty when none apply.
#[derive(Default)]
pub(super) struct MorphDeltas {
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
}

/// The morph target weights of a node's mesh at time `t`: a "weights" channel's value, else
/// the node's `weights`, else the mesh's, else zeros.
pub(super) fn morph_weights(
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    tracks: &[Track],
    t: f32,
) -> Vec<f32> {
    let mut weights: Vec<f32> = node
        .weights()
        .or_else(|| mesh.weights())
        .map(<[f32]>::to_vec)
        .unwrap_or_default();
    for track in tracks {
        if track.node == node.index() && track.curve.path == AnimatedPath::Weights {
            weights = track.curve.sample(t);
        }
    }
    weights
}

/// The matrix that carries normals through `m`: the inverse transpose of its linear part (the
/// linear part itself when that is singular).
pub(super) fn normal_matrix(m: Mat4) -> glam::Mat3 {
    let linear = glam::Mat3::from_mat4(m);
    if linear.determinant().abs() > 1e-12 {
        linear.inverse().transpose()
    } else {
        linear
    }
}

impl Reader<'_> {
    /// The summed, weighted morph target offsets of a primitive's positions and normals (empty
    /// lists when no target has a non-zero weight).
    pub(super) fn morph_deltas(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        weights: &[f32],
        n: usize,
    ) -> Result<MorphDeltas, ImportError> {
        let mut deltas = MorphDeltas::default();
        let targets: Vec<gltf::mesh::MorphTarget> = primitive.morph_targets().collect();
        if targets.is_empty() || weights.iter().all(|&w| w == 0.0) {
            return Ok(deltas);
        }
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let mut read_targets = reader.read_morph_targets();
        for (k, target) in targets.iter().enumerate() {
            let read = read_targets.next();
            let w = weights.get(k).copied().unwrap_or(0.0);
            if w == 0.0 {
                continue;
            }
            let (positions, normals, _) = read.unwrap_or((None, None, None));
            for (what, accessor, values, out) in [
                (
                    "POSITION",
                    target.positions(),
                    positions,
                    &mut deltas.positions,
                ),
                ("NORMAL", target.normals(), normals, &mut deltas.normals),
            ] {
                let Some(accessor) = accessor else {
                    continue;
                };
                let here = format!("{location}.targets[{k}].{what}");
                self.check_accessor(
                    &accessor,
                    &here,
                    Dimensions::Vec3,
                    &[DataType::F32],
                    Some(n),
                )?;
                let values: Vec<Vec3> = values
                    .ok_or_else(|| {
                        self.invalid(
                            format!("{here} (accessors[{}])", accessor.index()),
                            "the accessor reaches past the end of its buffer view or buffer",
                        )
                    })?
                    .map(Vec3::from)
                    .collect();
                if values.len() != n || values.iter().any(|v| !v.is_finite()) {
                    return Err(self.invalid(
                        format!("{here} (accessors[{}])", accessor.index()),
                        "the morph target's offsets are short or not finite",
                    ));
                }
                if out.is_empty() {
                    *out = vec![Vec3::ZERO; n];
                }
                for (o, v) in out.iter_mut().zip(values) {
                    *o += w * v;
                }
            }
        }
        Ok(deltas)
    }

    /// Each vertex's skinning matrix: its joints' matrices blended by its weights (sets
    /// `JOINTS_n`/`WEIGHTS_n` from 0 on); a vertex without weight keeps `rest`.
    pub(super) fn skinning(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        joints: &[Mat4],
        rest: Mat4,
        n: usize,
    ) -> Result<Vec<Mat4>, ImportError> {
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let mut blend = vec![Mat4::ZERO; n];
        let mut total = vec![0.0f32; n];
        for set in 0u32.. {
            let (Some(ja), Some(wa)) = (
                primitive.get(&gltf::Semantic::Joints(set)),
                primitive.get(&gltf::Semantic::Weights(set)),
            ) else {
                break;
            };
            let joints_at = format!("{location}.attributes.JOINTS_{set}");
            let weights_at = format!("{location}.attributes.WEIGHTS_{set}");
            self.check_accessor(
                &ja,
                &joints_at,
                Dimensions::Vec4,
                &[DataType::U8, DataType::U16],
                Some(n),
            )?;
            self.check_accessor(
                &wa,
                &weights_at,
                Dimensions::Vec4,
                &[DataType::F32, DataType::U8, DataType::U16],
                Some(n),
            )?;
            let short = |at: &str, a: &gltf::Accessor| {
                self.invalid(
                    format!("{at} (accessors[{}])", a.index()),
                    "the accessor reaches past the end of its buffer view or buffer",
                )
            };
            let js: Vec<[u16; 4]> = reader
                .read_joints(set)
                .ok_or_else(|| short(&joints_at, &ja))?
                .into_u16()
                .collect();
            let ws: Vec<[f32; 4]> = reader
                .read_weights(set)
                .ok_or_else(|| short(&weights_at, &wa))?
                .into_f32()
                .collect();
            if js.len() != n {
                return Err(short(&joints_at, &ja));
            }
            if ws.len() != n {
                return Err(short(&weights_at, &wa));
            }
            for v in 0..n {
                for c in 0..4 {
                    let w = ws[v][c];
                    if !w.is_finite() {
                        return Err(self.invalid(weights_at, format!("weight {v} is not finite")));
                    }
                    if w == 0.0 {
                        continue;
                    }
                    let j = js[v][c] as usize;
                    let Some(m) = joints.get(j) else {
                        return Err(self.invalid(
                            joints_at,
                            format!(
                                "vertex {v} uses joint {j} but the skin has {} joints",
                                joints.len()
                            ),
                        ));
                    };
                    blend[v] += *m * w;
                    total[v] += w;
                }
            }
        }
        Ok(blend
            .into_iter()
            .zip(total)
            .map(|(m, t)| if t > 0.0 { m * (1.0 / t) } else { rest })
            .collect())
    }

    /// A skin's joint matrices at time `t`: each joint's world matrix times its inverse bind
    /// matrix.
    pub(super) fn joint_matrices(
        &self,
        skin: &gltf::Skin,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        tracks: &[Track],
        parents: &[Option<usize>],
        t: f32,
    ) -> Result<Vec<Mat4>, ImportError> {
        let here = format!("skins[{}]", skin.index());
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_binds: Vec<Mat4> = match skin.inverse_bind_matrices() {
            Some(accessor) => {
                let at = format!("{here}.inverseBindMatrices");
                self.check_accessor(&accessor, &at, Dimensions::Mat4, &[DataType::F32], None)?;
                let reader = skin.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
                let matrices: Vec<Mat4> = reader
                    .read_inverse_bind_matrices()
                    .map(|it| it.map(|m| Mat4::from_cols_array_2d(&m)).collect())
                    .unwrap_or_default();
                if matrices.len() != joints.len() || matrices.iter().any(|m| !m.is_finite()) {
                    return Err(self.invalid(
                        format!("{at} (accessors[{}])", accessor.index()),
                        format!(
                            "expected {} finite matrices, one per joint, found {}",
                            joints.len(),
                            matrices.len()
                        ),
                    ));
                }
                matrices
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let nodes: Vec<gltf::Node> = document.nodes().collect();
        let mut out = Vec::with_capacity(joints.len());
        for (&joint, inverse_bind) in joints.iter().zip(inverse_binds) {
            let mut world = Mat4::IDENTITY;
            let mut current = Some(joint);
            let mut steps = 0;
            while let Some(i) = current {
                steps += 1;
                if steps > nodes.len() {
                    return Err(self.invalid(
                        format!("nodes[{joint}]"),
                        "the node hierarchy has a cycle above this joint",
                    ));
                }
                world = local_matrix(&nodes[i], tracks, t) * world;
                current = parents[i];
            }
            out.push(world * inverse_bind);
        }
        Ok(out)
    }
}
