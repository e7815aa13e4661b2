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
        self.walk_nodes(roots, times, tracks, document.nodes().len())
    }

    /// Walks the trees under `roots` depth-first (pre-order, children in order) with an
    /// explicit stack, so a hierarchy of any depth is walked without recursion; a node met again
    /// below itself is a cycle (an error), and a node met again elsewhere (a file that shares
    /// children) is placed again, up to [`MAX_PLACED_NODES`] placements.
    fn walk_nodes<'a>(
        &mut self,
        roots: Vec<gltf::Node<'a>>,
        times: &[f32],
        tracks: &[Track],
        node_count: usize,
    ) -> Result<Vec<Placed<'a>>, ImportError> {
        enum Step<'a> {
            /// Place the node under the parent world matrices at `placed[parent]`.
            Enter(gltf::Node<'a>, Option<usize>),
            /// Every child of the node is done: it is no longer an ancestor.
            Leave(usize),
        }
        let mut placed: Vec<Placed<'a>> = Vec::new();
        let mut on_path = vec![false; node_count];
        let mut stack: Vec<Step<'a>> = roots
            .into_iter()
            .rev()
            .map(|r| Step::Enter(r, None))
            .collect();
        let identity = vec![Mat4::IDENTITY; times.len()];
        while let Some(step) = stack.pop() {
            let (node, parent) = match step {
                Step::Leave(index) => {
                    on_path[index] = false;
                    continue;
                }
                Step::Enter(node, parent) => (node, parent),
            };
            let index = node.index();
            if on_path.get(index).copied().unwrap_or(true) {
                return Err(self.invalid(
                    format!("nodes[{index}]"),
                    "the node hierarchy has a cycle: the node is its own ancestor",
                ));
            }
            if placed.len() >= MAX_PLACED_NODES {
                return Err(self.invalid(
                    format!("nodes[{index}]"),
                    format!(
                        "the scene places more than {MAX_PLACED_NODES} nodes (nodes shared \
                         between parents are placed once per parent)"
                    ),
                ));
            }
            let parents = parent.map_or(identity.as_slice(), |p| placed[p].worlds.as_slice());
            let mut worlds = Vec::with_capacity(parents.len());
            for (&parent, &time) in parents.iter().zip(times) {
                let local = local_matrix(&node, tracks, time);
                if !local.is_finite() {
                    return Err(self.invalid(
                        format!("nodes[{index}]"),
                        format!("the node's transform is not finite at time {time}"),
                    ));
                }
                worlds.push(parent * local);
            }
            on_path[index] = true;
            stack.push(Step::Leave(index));
            let me = placed.len();
            let children: Vec<gltf::Node<'a>> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| Step::Enter(c, Some(me))));
            placed.push(Placed { node, worlds });
        }
        Ok(placed)
    }
}

/// Most node placements one scene may make: a node shared by several parents is placed once
/// per path to it, so a small file could otherwise ask for exponentially many.
pub(super) const MAX_PLACED_NODES: usize = 1 << 21;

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
