//! The node hierarchy: walking the chosen scene depth-first, each node's world matrix at every
//! requested time (parent · child, local transforms driven by the animation tracks), and each
//! node's parent.

use glam::{Mat4, Quat, Vec3};

use super::animation::{AnimatedPath, Track, TryNormalizeQuat};
use super::Reader;
use crate::ImportError;

/// A node met walking the hierarchy, with its world matrix at each requested time.
pub(super) struct Placed<'a> {
    pub(super) node: gltf::Node<'a>,
    pub(super) worlds: Vec<Mat4>,
}

impl Placed<'_> {
    /// The world matrix at the first requested time.
    pub(super) fn world(&self) -> Mat4 {
        self.worlds[0]
    }
}

impl Reader<'_> {
    /// The nodes of the chosen scene in depth-first order, each with its world matrix.
    pub(super) fn walk_scene<'a>(
        &mut self,
        document: &'a gltf::Document,
        scene_index: Option<usize>,
        times: &[f32],
        tracks: &[Track],
    ) -> Result<Vec<Placed<'a>>, ImportError> {
        let roots: Vec<gltf::Node<'a>> = match scene_index {
            Some(i) => match document.scenes().nth(i) {
                Some(scene) => scene.nodes().collect(),
                None => {
                    return Err(self.invalid(
                        "scenes",
                        format!(
                            "scene {i} was asked for but the file has {} scenes",
                            document.scenes().len()
                        ),
                    ))
                }
            },
            None => match document
                .default_scene()
                .or_else(|| document.scenes().next())
            {
                Some(scene) => scene.nodes().collect(),
                None => {
                    // No scene: every node that is nobody's child.
                    let mut is_child = vec![false; document.nodes().len()];
                    for node in document.nodes() {
                        for child in node.children() {
                            is_child[child.index()] = true;
                        }
                    }
                    if document.nodes().len() > 0 {
                        self.warnings
                            .push("the file has no scene: all root nodes are read".into());
                    }
                    document.nodes().filter(|n| !is_child[n.index()]).collect()
                }
            },
        };
        let mut placed = Vec::new();
        let mut ancestors = Vec::new();
        for root in roots {
            let parents = vec![Mat4::IDENTITY; times.len()];
            let mut walk = Walk {
                times,
                tracks,
                ancestors: &mut ancestors,
                placed: &mut placed,
            };
            self.walk_node(root, &parents, &mut walk)?;
        }
        Ok(placed)
    }

    fn walk_node<'a>(
        &mut self,
        node: gltf::Node<'a>,
        parents: &[Mat4],
        walk: &mut Walk<'a, '_>,
    ) -> Result<(), ImportError> {
        let index = node.index();
        if walk.ancestors.contains(&index) {
            return Err(self.invalid(
                format!("nodes[{index}]"),
                "the node hierarchy has a cycle: the node is its own ancestor",
            ));
        }
        let mut worlds = Vec::with_capacity(parents.len());
        for (&parent, &time) in parents.iter().zip(walk.times) {
            let local = local_matrix(&node, walk.tracks, time);
            if !local.is_finite() {
                return Err(self.invalid(
                    format!("nodes[{index}]"),
                    format!("the node's transform is not finite at time {time}"),
                ));
            }
            worlds.push(parent * local);
        }
        walk.ancestors.push(index);
        let children: Vec<gltf::Node<'a>> = node.children().collect();
        walk.placed.push(Placed {
            node,
            worlds: worlds.clone(),
        });
        for child in children {
            self.walk_node(child, &worlds, walk)?;
        }
        walk.ancestors.pop();
        Ok(())
    }
}

/// What a walk down the node hierarchy carries along.
struct Walk<'a, 'w> {
    times: &'w [f32],
    tracks: &'w [Track],
    ancestors: &'w mut Vec<usize>,
    placed: &'w mut Vec<Placed<'a>>,
}

/// Each node's parent, if any.
pub(super) fn parent_indices(document: &gltf::Document) -> Vec<Option<usize>> {
    let mut parents = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            parents[child.index()] = Some(node.index());
        }
    }
    parents
}

/// A node's local matrix at time `t`, its translation, rotation and scale driven by the
/// tracks aimed at it (a node given by a `matrix` is never animated).
pub(super) fn local_matrix(node: &gltf::Node, tracks: &[Track], t: f32) -> Mat4 {
    let mine = || {
        tracks
            .iter()
            .filter(|k| k.node == node.index() && k.curve.path != AnimatedPath::Weights)
    };
    match node.transform() {
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } if mine().next().is_some() => {
            let (mut tr, mut rot, mut sc) = (
                Vec3::from(translation),
                Quat::from_array(rotation),
                Vec3::from(scale),
            );
            for track in mine() {
                let v = track.curve.sample(t);
                match track.curve.path {
                    AnimatedPath::Translation => tr = Vec3::from_slice(&v),
                    AnimatedPath::Rotation => rot = Quat::from_slice(&v),
                    AnimatedPath::Scale => sc = Vec3::from_slice(&v),
                    AnimatedPath::Weights => {}
                }
            }
            Mat4::from_scale_rotation_translation(sc, rot.try_normalize_quat(), tr)
        }
        other => Mat4::from_cols_array_2d(&other.matrix()),
    }
}
