//! OpenSubdiv's subdivision tags (`t crease …`): parsed from the normalised text, and applied to
//! the meshes by making them Catmull-Clark cages.

use super::check::finite;
use super::{at_line, SubdivisionTags};
use crate::scene::{InterpolateBoundary, Object, Primitive};
use crate::subdivision;
use crate::ImportError;
use glam::Vec3;
use std::path::Path;

/// The positions of the `v` lines of normalised text, parsed as `tobj` parses them (unparsable
/// ones, already reported by [`check`](super::check::check), are NaN and match nothing).
pub(super) fn file_positions(text: &str) -> Vec<Vec3> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|rest| {
            let mut w = rest
                .split_whitespace()
                .map(|x| x.parse::<f32>().unwrap_or(f32::NAN));
            let mut next = || w.next().unwrap_or(f32::NAN);
            Vec3::new(next(), next(), next())
        })
        .collect()
}

/// The objects as Catmull-Clark cages carrying the file's subdivision tags. Tags name the
/// file's vertices and faces; the objects' vertices are `tobj`'s (split where texture
/// coordinates differ), so each object is welded by position ([`subdivision::cage_from_polygons`])
/// and a tag vertex is found by its position, a tag face by counting faces through the objects.
pub(super) fn tagged_cages(
    objects: Vec<Object>,
    tags: &SubdivisionTags,
    positions: &[Vec3],
    warnings: &mut Vec<String>,
) -> Vec<Object> {
    let mut first_face = 0u32;
    let mut out = Vec::with_capacity(objects.len());
    for mut object in objects {
        let Primitive::PolygonMesh {
            points,
            face_vertex_counts,
            face_vertex_indices,
            st,
            ..
        } = &object.primitive
        else {
            out.push(object);
            continue;
        };
        let mut w = Vec::new();
        let welded = subdivision::cage_from_polygons(
            points,
            face_vertex_counts,
            face_vertex_indices,
            st.as_deref(),
            &mut w,
        );
        warnings.extend(
            w.into_iter()
                .map(|m| format!("object `{}`: {m}", object.name)),
        );
        let by_position: std::collections::HashMap<[u32; 3], u32> = points
            .iter()
            .zip(&welded.vertex_map)
            .map(|(p, &v)| ((*p + Vec3::ZERO).to_array().map(f32::to_bits), v))
            .collect();
        let vertex = |file_index: u32| {
            positions
                .get(file_index as usize)
                .and_then(|p| by_position.get(&(*p + Vec3::ZERO).to_array().map(f32::to_bits)))
                .copied()
        };
        let faces = face_vertex_counts.len() as u32;
        let mut mesh = welded.mesh;
        mesh.creases = tags
            .creases
            .iter()
            .filter_map(|&([a, b], s)| Some(([vertex(a)?, vertex(b)?], s)))
            .collect();
        mesh.corners = tags
            .corners
            .iter()
            .filter_map(|&(v, s)| Some((vertex(v)?, s)))
            .collect();
        mesh.holes = tags
            .holes
            .iter()
            .filter(|&&f| f >= first_face && f < first_face + faces)
            .filter_map(|&f| welded.face_map[(f - first_face) as usize])
            .collect();
        if let Some(rule) = tags.interpolate_boundary {
            mesh.interpolate_boundary = match rule {
                0 => InterpolateBoundary::None,
                2 => InterpolateBoundary::EdgeOnly,
                _ => InterpolateBoundary::EdgeAndCorner,
            };
        }
        first_face += faces;
        if mesh.face_vertex_counts.is_empty() {
            continue;
        }
        object.primitive = Primitive::SubdivisionMesh(mesh);
        out.push(object);
    }
    out
}

/// Parses the `t` lines of normalised OBJ text.
pub(super) fn parse_tags(text: &str, path: &Path) -> Result<SubdivisionTags, ImportError> {
    let (mut vertices, mut faces) = (0u64, 0u64);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => vertices += 1,
            Some("f") if words.count() >= 3 => faces += 1,
            _ => {}
        }
    }
    let mut tags = SubdivisionTags::default();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        if words.next() != Some("t") {
            continue;
        }
        let name = words
            .next()
            .ok_or_else(|| at_line(path, n, "a tag has no name".to_string()))?;
        let counts = words.next().unwrap_or("");
        let counts: Vec<usize> = counts
            .split('/')
            .map(str::parse)
            .collect::<Result<_, _>>()
            .ok()
            .filter(|c: &Vec<usize>| c.len() == 3)
            .ok_or_else(|| {
                at_line(
                    path,
                    n,
                    format!("tag `{name}` needs its argument counts as nint/nfloat/nstring"),
                )
            })?;
        let args: Vec<&str> = words.collect();
        let announced = counts
            .iter()
            .try_fold(0u64, |sum, &c| sum.checked_add(c as u64));
        if announced != Some(args.len() as u64) {
            return Err(at_line(
                path,
                n,
                format!(
                    "tag `{name}` announces {}/{}/{} arguments but has {}",
                    counts[0],
                    counts[1],
                    counts[2],
                    args.len()
                ),
            ));
        }
        let (ints, rest) = args.split_at(counts[0]);
        let floats = &rest[..counts[1]];
        let ints: Vec<u32> = ints
            .iter()
            .map(|w| w.parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                at_line(
                    path,
                    n,
                    format!("tag `{name}`: an index is not a non-negative integer"),
                )
            })?;
        let floats: Vec<f32> = floats
            .iter()
            .map(|w| finite(Some(w), &format!("tag `{name}` value"), path, n))
            .collect::<Result<_, _>>()?;
        let check_range = |what: &str, index: u32, count: u64| {
            if u64::from(index) < count {
                Ok(())
            } else {
                Err(at_line(
                    path,
                    n,
                    format!("tag `{name}` names {what} {index}, but the file has {count}"),
                ))
            }
        };
        // One value for every element, or one for each.
        let value = |k: usize, elements: usize| -> Result<f32, ImportError> {
            match floats.len() {
                1 => Ok(floats[0]),
                l if l == elements => Ok(floats[k]),
                l => Err(at_line(
                    path,
                    n,
                    format!("tag `{name}` has {l} values for {elements} elements"),
                )),
            }
        };
        match name {
            "crease" => {
                if ints.is_empty() || ints.len() % 2 != 0 {
                    return Err(at_line(
                        path,
                        n,
                        "a crease needs pairs of vertex indices".to_string(),
                    ));
                }
                let edges = ints.len() / 2;
                for (k, pair) in ints.chunks_exact(2).enumerate() {
                    check_range("vertex", pair[0], vertices)?;
                    check_range("vertex", pair[1], vertices)?;
                    tags.creases.push(([pair[0], pair[1]], value(k, edges)?));
                }
            }
            "corner" => {
                for (k, &v) in ints.iter().enumerate() {
                    check_range("vertex", v, vertices)?;
                    tags.corners.push((v, value(k, ints.len())?));
                }
            }
            "hole" => {
                for &f in &ints {
                    check_range("face", f, faces)?;
                    tags.holes.push(f);
                }
            }
            "interpolateboundary" => {
                let &[rule] = ints.as_slice() else {
                    return Err(at_line(
                        path,
                        n,
                        "interpolateboundary needs one integer".to_string(),
                    ));
                };
                tags.interpolate_boundary = Some(rule);
            }
            _ => {}
        }
    }
    Ok(tags)
}
