//! Mesh primitives: checking accessors before they are read, turning a primitive into a
//! triangle mesh (triangulating strips and fans), and computing normals when the file has none.

use glam::{Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use super::deform::Pose;
use super::Reader;
use crate::scene::{Deformation, Primitive, TimeSample, TimeSamples};
use crate::ImportError;

/// A primitive read as a triangle mesh: its shape at the first pose, and its deformation over
/// the poses (empty when it has one shape).
pub(super) type Shaped = (Primitive, TimeSamples<Deformation>);

impl Reader<'_> {
    /// Checks that an accessor has one of the allowed shapes and can be read safely.
    pub(super) fn check_accessor(
        &self,
        accessor: &gltf::Accessor,
        location: &str,
        dimensions: Dimensions,
        types: &[DataType],
        expected_count: Option<usize>,
    ) -> Result<(), ImportError> {
        let here = format!("{location} (accessors[{}])", accessor.index());
        if accessor.dimensions() != dimensions || !types.contains(&accessor.data_type()) {
            return Err(self.invalid(
                here,
                format!(
                    "expected a {dimensions:?} of {types:?}, found a {:?} of {:?}",
                    accessor.dimensions(),
                    accessor.data_type()
                ),
            ));
        }
        if accessor.count() == 0 {
            return Err(self.invalid(here, "the accessor has no elements"));
        }
        if let Some(n) = expected_count {
            if accessor.count() != n {
                return Err(self.invalid(
                    here,
                    format!(
                        "the accessor has {} elements but the primitive has {n} vertices",
                        accessor.count()
                    ),
                ));
            }
        }
        if accessor.view().is_none() && accessor.sparse().is_none() {
            // All zeros by the specification; the gltf crate cannot read that.
            return Err(self.invalid(here, "accessors without a buffer view are not supported"));
        }
        if let Some(view) = accessor.view() {
            if let Some(stride) = view.stride() {
                if stride < accessor.size() {
                    return Err(self.invalid(
                        here,
                        format!(
                            "the buffer view's stride {stride} is smaller than an element ({} bytes)",
                            accessor.size()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// One primitive as a triangle mesh posed at each of `poses` (none: as the file gives
    /// it), `None` (with a warning) when it is skipped.
    pub(super) fn read_primitive(
        &mut self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        location: &str,
        poses: &[Pose],
    ) -> Result<Option<Shaped>, ImportError> {
        let mode = primitive.mode();
        match mode {
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => {
                self.warnings.push(format!(
                    "{location}: {mode:?} primitives are not rendered and are skipped"
                ));
                return Ok(None);
            }
        }
        let Some(position_accessor) = primitive.get(&gltf::Semantic::Positions) else {
            self.warnings.push(format!(
                "{location}: the primitive has no POSITION and is skipped"
            ));
            return Ok(None);
        };
        if position_accessor.count() == 0 {
            self.warnings
                .push(format!("{location}: the primitive is empty and is skipped"));
            return Ok(None);
        }
        let path = self.path;
        let out_of_range = |what: &str, accessor: &gltf::Accessor| ImportError::Invalid {
            path: path.to_path_buf(),
            location: format!("{location}.{what} (accessors[{}])", accessor.index()),
            message: "the accessor reaches past the end of its buffer view or buffer".to_string(),
        };
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));

        let positions_at = format!("{location}.attributes.POSITION");
        self.check_accessor(
            &position_accessor,
            &positions_at,
            Dimensions::Vec3,
            &[DataType::F32],
            None,
        )?;
        let points: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| out_of_range("attributes.POSITION", &position_accessor))?
            .map(Vec3::from)
            .collect();
        let n = position_accessor.count();
        if points.len() != n {
            return Err(out_of_range("attributes.POSITION", &position_accessor));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(self.invalid(
                positions_at,
                format!("position {i} is not finite: {}", points[i]),
            ));
        }
        let vertex_list: Vec<u32> = match primitive.indices() {
            Some(accessor) => {
                self.check_accessor(
                    &accessor,
                    &format!("{location}.indices"),
                    Dimensions::Scalar,
                    &[DataType::U8, DataType::U16, DataType::U32],
                    None,
                )?;
                let indices: Vec<u32> = reader
                    .read_indices()
                    .ok_or_else(|| out_of_range("indices", &accessor))?
                    .into_u32()
                    .collect();
                if indices.len() != accessor.count() {
                    return Err(out_of_range("indices", &accessor));
                }
                if let Some(k) = indices.iter().position(|&i| i as usize >= n) {
                    return Err(self.invalid(
                        format!("{location}.indices (accessors[{}])", accessor.index()),
                        format!(
                            "index {k} is {} but the primitive has only {n} vertices",
                            indices[k]
                        ),
                    ));
                }
                indices
            }
            None => (0..n as u32).collect(),
        };
        let face_vertex_indices = triangulate(mode, &vertex_list);
        if mode == Mode::Triangles && vertex_list.len() % 3 != 0 {
            self.warnings.push(format!(
                "{location}: {} vertices do not make whole triangles; the last {} are ignored",
                vertex_list.len(),
                vertex_list.len() % 3
            ));
        }
        if face_vertex_indices.is_empty() {
            self.warnings.push(format!(
                "{location}: the primitive has no triangles and is skipped"
            ));
            return Ok(None);
        }

        let normals = match primitive.get(&gltf::Semantic::Normals) {
            Some(accessor) => {
                self.check_accessor(
                    &accessor,
                    &format!("{location}.attributes.NORMAL"),
                    Dimensions::Vec3,
                    &[DataType::F32],
                    Some(n),
                )?;
                let normals: Vec<Vec3> = reader
                    .read_normals()
                    .ok_or_else(|| out_of_range("attributes.NORMAL", &accessor))?
                    .map(Vec3::from)
                    .collect();
                if normals.len() != n {
                    return Err(out_of_range("attributes.NORMAL", &accessor));
                }
                if let Some(i) = normals.iter().position(|v| !v.is_finite()) {
                    return Err(self.invalid(
                        format!("{location}.attributes.NORMAL"),
                        format!("normal {i} is not finite"),
                    ));
                }
                Some(normals)
            }
            None => None,
        };

        let st = self.read_tex_coords(primitive, &reader, location, 0, n)?;
        let st1 = self.read_tex_coords(primitive, &reader, location, 1, n)?;
        let colors = match primitive.get(&gltf::Semantic::Colors(0)) {
            Some(accessor) => {
                let dims = accessor.dimensions();
                let dims = if dims == Dimensions::Vec4 {
                    Dimensions::Vec4
                } else {
                    Dimensions::Vec3
                };
                self.check_accessor(
                    &accessor,
                    &format!("{location}.attributes.COLOR_0"),
                    dims,
                    &[DataType::F32, DataType::U8, DataType::U16],
                    Some(n),
                )?;
                // RGB gets alpha 1; alpha is clamped to [0, 1] as glTF's opacity is.
                let colors: Vec<Vec4> = reader
                    .read_colors(0)
                    .ok_or_else(|| out_of_range("attributes.COLOR_0", &accessor))?
                    .into_rgba_f32()
                    .map(|c| {
                        let c = Vec4::from(c);
                        c.truncate().max(Vec3::ZERO).extend(c.w.clamp(0.0, 1.0))
                    })
                    .collect();
                if colors.len() != n || !colors.iter().all(|c| c.is_finite()) {
                    return Err(self.invalid(
                        format!("{location}.attributes.COLOR_0"),
                        "the colours are not one finite value per vertex",
                    ));
                }
                Some(colors)
            }
            None => None,
        };

        let mut shapes = Vec::with_capacity(poses.len().max(1));
        if poses.is_empty() {
            shapes.push((points, normals));
        } else {
            let deformers = self.deformers(primitive, buffers, location, poses, n)?;
            for pose in poses {
                let shape = deformers.pose(pose, &points, normals.as_deref());
                if let Some(i) = shape.0.iter().position(|p| !p.is_finite()) {
                    return Err(self.invalid(
                        &positions_at,
                        format!(
                            "deformed position {i} is not finite at {} s: {}",
                            pose.time, shape.0[i]
                        ),
                    ));
                }
                shapes.push(shape);
            }
        }
        let shapes: Vec<(Vec<Vec3>, Vec<Vec3>)> = shapes
            .into_iter()
            .map(|(points, normals)| {
                let normals =
                    normals.unwrap_or_else(|| vertex_normals(&points, &face_vertex_indices));
                (points, normals)
            })
            .collect();
        let (points, normals) = shapes[0].clone();
        // A shape that does not change over the poses is the primitive's own.
        let deformation = if shapes.iter().all(|(p, _)| *p == points) {
            Vec::new()
        } else {
            shapes
                .into_iter()
                .zip(poses)
                .map(|((points, normals), pose)| TimeSample {
                    time: pose.time,
                    value: Deformation {
                        points,
                        normals: Some(normals),
                    },
                })
                .collect()
        };
        let mesh = Primitive::PolygonMesh {
            face_vertex_counts: vec![3; face_vertex_indices.len() / 3],
            points,
            face_vertex_indices,
            normals: Some(normals),
            st,
            st_indices: None,
            st1,
            colors,
        };
        Ok(Some((mesh, deformation)))
    }

    /// Texture coordinate set `set` of a primitive with `n` vertices, if it has one.
    fn read_tex_coords<'a, 's, F>(
        &self,
        primitive: &gltf::Primitive,
        reader: &gltf::mesh::Reader<'a, 's, F>,
        location: &str,
        set: u32,
        n: usize,
    ) -> Result<Option<Vec<[f32; 2]>>, ImportError>
    where
        F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    {
        let Some(accessor) = primitive.get(&gltf::Semantic::TexCoords(set)) else {
            return Ok(None);
        };
        let at = format!("{location}.attributes.TEXCOORD_{set}");
        self.check_accessor(
            &accessor,
            &at,
            Dimensions::Vec2,
            &[DataType::F32, DataType::U8, DataType::U16],
            Some(n),
        )?;
        let st: Vec<[f32; 2]> = match reader.read_tex_coords(set) {
            Some(read) => read.into_f32().collect(),
            None => Vec::new(),
        };
        if st.len() != n {
            return Err(self.invalid(
                format!("{at} (accessors[{}])", accessor.index()),
                "the accessor reaches past the end of its buffer view or buffer",
            ));
        }
        if !st.iter().flatten().all(|x| x.is_finite()) {
            return Err(self.invalid(at, "a texture coordinate is not finite"));
        }
        Ok(Some(st))
    }
}

/// Triangles (3 vertex indices each) of a triangle-list, -strip or -fan vertex sequence, in the
/// winding the glTF specification gives; triangles repeating a vertex are dropped.
fn triangulate(mode: Mode, v: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(v.len() * 3);
    let mut push = |a: u32, b: u32, c: u32| {
        if a != b && b != c && a != c {
            out.extend_from_slice(&[a, b, c]);
        }
    };
    match mode {
        Mode::TriangleStrip => {
            for i in 0..v.len().saturating_sub(2) {
                if i % 2 == 0 {
                    push(v[i], v[i + 1], v[i + 2]);
                } else {
                    push(v[i], v[i + 2], v[i + 1]);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 0..v.len().saturating_sub(2) {
                push(v[i + 1], v[i + 2], v[0]);
            }
        }
        _ => {
            for t in v.chunks_exact(3) {
                push(t[0], t[1], t[2]);
            }
        }
    }
    out
}

/// Per-vertex normals: the area-weighted sum of the normals of the triangles using each vertex.
/// A vertex no triangle gives a direction gets +Y.
fn vertex_normals(points: &[Vec3], triangles: &[u32]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; points.len()];
    for t in triangles.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        // Twice the triangle's area times its unit normal.
        let n = (points[b] - points[a]).cross(points[c] - points[a]);
        normals[a] += n;
        normals[b] += n;
        normals[c] += n;
    }
    normals
        .into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}
