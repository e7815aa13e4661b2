//! A bounding volume hierarchy over triangles: binned surface-area-heuristic build (Wald 2007),
//! nodes flattened depth first, traversal with a fixed stack visiting every hit.

use glam::Vec3;

use super::triangle::Ray;

/// Bins per axis of the SAH build.
const BINS: usize = 16;
/// Most triangles a leaf holds when the SAH would keep more (past this, split at the median).
const MAX_LEAF: usize = 8;
/// Depth past which splits are made at the median, which bounds the depth of any tree.
const SAH_DEPTH: usize = 40;
/// Traversal stack size: enough for `SAH_DEPTH` plus median splits of 2³² triangles.
const STACK: usize = SAH_DEPTH + 40;

/// One node: a box and either two children (`count == 0`; the left child follows the node, the
/// right is at `index`) or the triangles `index .. index + count`.
#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    index: u32,
    count: u32,
}

/// The hierarchy and its triangles, in leaf order.
#[derive(Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle corners.
    triangles: Vec<[Vec3; 3]>,
    /// Per triangle, the caller's tag (reordered with the triangles).
    tags: Vec<u32>,
}

/// A triangle's bound and centroid during the build.
#[derive(Clone, Copy)]
struct Item {
    min: Vec3,
    max: Vec3,
    centroid: Vec3,
    index: u32,
}

fn area(min: Vec3, max: Vec3) -> f32 {
    let d = (max - min).max(Vec3::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

impl Bvh {
    /// Builds the hierarchy over `triangles`, each with a `tag` (the same length).
    pub fn build(triangles: Vec<[Vec3; 3]>, tags: Vec<u32>) -> Bvh {
        assert_eq!(triangles.len(), tags.len());
        let mut items: Vec<Item> = triangles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let min = t[0].min(t[1]).min(t[2]);
                let max = t[0].max(t[1]).max(t[2]);
                Item {
                    min,
                    max,
                    centroid: (min + max) * 0.5,
                    index: i as u32,
                }
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * items.len() / MAX_LEAF.max(1) + 1);
        if !items.is_empty() {
            build_node(&mut items, 0, 0, &mut nodes);
        }
        let order: Vec<usize> = items.iter().map(|it| it.index as usize).collect();
        Bvh {
            nodes,
            triangles: order.iter().map(|&i| triangles[i]).collect(),
            tags: order.iter().map(|&i| tags[i]).collect(),
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Bytes held by the nodes and triangles.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.triangles.len() * (std::mem::size_of::<[Vec3; 3]>() + 4)
    }

    /// Calls `hit(tag, barycentric)` for every triangle the ray meets strictly between `t_min`
    /// and `t_max`, in no particular order, until `hit` returns `false`; `barycentric` are the
    /// hit's weights of the triangle's corners.
    #[inline]
    pub fn for_each_hit(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        mut hit: impl FnMut(u32, Vec3) -> bool,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let mut n = stack[top] as usize;
            loop {
                let node = &self.nodes[n];
                if !ray.hits_box(node.min, node.max, t_min, t_max) {
                    break;
                }
                if node.count > 0 {
                    let start = node.index as usize;
                    for i in start..start + node.count as usize {
                        let [a, b, c] = self.triangles[i];
                        if let Some((_, bary)) = ray.hit_triangle_at(a, b, c, t_min, t_max) {
                            if !hit(self.tags[i], bary) {
                                return;
                            }
                        }
                    }
                    break;
                }
                // Visit the left child now, the right later.
                stack[top] = node.index;
                top += 1;
                n += 1;
            }
        }
    }
}

/// Builds the subtree over `items` (which it reorders), appending its nodes depth first.
/// `offset` is the position of `items[0]` among all triangles.
fn build_node(items: &mut [Item], offset: usize, depth: usize, nodes: &mut Vec<Node>) {
    let (min, max) = items
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), it| {
            (lo.min(it.min), hi.max(it.max))
        });
    let me = nodes.len();
    nodes.push(Node {
        min,
        max,
        index: offset as u32,
        count: items.len() as u32,
    });
    if items.len() <= 2 {
        return;
    }
    let (cmin, cmax) = items
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), it| {
            (lo.min(it.centroid), hi.max(it.centroid))
        });
    let extent = cmax - cmin;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = if extent[axis] <= 0.0 {
        // Every centroid at one point: no plane separates them.
        if items.len() <= MAX_LEAF {
            return;
        }
        items.len() / 2
    } else if depth >= SAH_DEPTH {
        median(items, axis)
    } else {
        match sah_split(items, axis, cmin[axis], extent[axis], area(min, max)) {
            Some(m) => m,
            None if items.len() <= MAX_LEAF => return,
            None => median(items, axis),
        }
    };
    let (left, right) = items.split_at_mut(mid);
    build_node(left, offset, depth + 1, nodes);
    let right_index = nodes.len() as u32;
    build_node(right, offset + mid, depth + 1, nodes);
    nodes[me].index = right_index;
    nodes[me].count = 0;
}

/// Splits at the median centroid along `axis`; returns the left count.
fn median(items: &mut [Item], axis: usize) -> usize {
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    mid
}

/// The best binned SAH split along `axis`, partitioning `items`; `None` when a leaf is cheaper.
fn sah_split(
    items: &mut [Item],
    axis: usize,
    c0: f32,
    extent: f32,
    parent_area: f32,
) -> Option<usize> {
    let scale = BINS as f32 / extent;
    let bin_of = |c: f32| (((c - c0) * scale) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    let mut bounds = [(Vec3::INFINITY, Vec3::NEG_INFINITY); BINS];
    for it in items.iter() {
        let b = bin_of(it.centroid[axis]);
        counts[b] += 1;
        bounds[b] = (bounds[b].0.min(it.min), bounds[b].1.max(it.max));
    }
    // Areas and counts of everything right of each plane, swept from the right.
    let mut right_area = [0.0f32; BINS];
    let mut right_count = [0usize; BINS];
    let (mut lo, mut hi, mut n) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0);
    for b in (1..BINS).rev() {
        lo = lo.min(bounds[b].0);
        hi = hi.max(bounds[b].1);
        n += counts[b];
        right_area[b] = area(lo, hi);
        right_count[b] = n;
    }
    let (mut lo, mut hi, mut n) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0);
    let mut best = (f32::INFINITY, 0);
    for b in 1..BINS {
        lo = lo.min(bounds[b - 1].0);
        hi = hi.max(bounds[b - 1].1);
        n += counts[b - 1];
        if n == 0 || right_count[b] == 0 {
            continue;
        }
        let cost = area(lo, hi) * n as f32 + right_area[b] * right_count[b] as f32;
        if cost < best.0 {
            best = (cost, b);
        }
    }
    // Traversal costs about one triangle test per node visited.
    let leaf_cost = items.len() as f32;
    let split_cost = 1.0 + best.0 / parent_area.max(f32::MIN_POSITIVE);
    if best.1 == 0 || (split_cost >= leaf_cost && items.len() <= MAX_LEAF) {
        return None;
    }
    let plane = best.1;
    let mut left = 0;
    for i in 0..items.len() {
        if bin_of(items[i].centroid[axis]) < plane {
            items.swap(i, left);
            left += 1;
        }
    }
    Some(left)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of small triangles in the plane z = `z`, `n` × `n` over [0, 1]².
    fn sheet(n: usize, z: f32) -> Vec<[Vec3; 3]> {
        let mut t = Vec::new();
        let s = 1.0 / n as f32;
        for j in 0..n {
            for i in 0..n {
                let p = |a: usize, b: usize| Vec3::new(a as f32 * s, b as f32 * s, z);
                t.push([p(i, j), p(i + 1, j), p(i, j + 1)]);
                t.push([p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
        t
    }

    #[test]
    fn finds_the_same_hits_as_testing_every_triangle() {
        let mut tris = sheet(20, 1.0);
        tris.extend(sheet(13, 2.0));
        let tags: Vec<u32> = (0..tris.len() as u32).collect();
        let bvh = Bvh::build(tris.clone(), tags);
        assert_eq!(bvh.len(), tris.len());
        for k in 0..300 {
            let x = (k as f32 * 0.618_034).fract() * 1.2 - 0.1;
            let y = (k as f32 * 0.414_213_5).fract() * 1.2 - 0.1;
            let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::new(x - 0.5, y - 0.5, 3.0));
            let mut found = Vec::new();
            bvh.for_each_hit(&ray, 0.0, f32::INFINITY, |tag, _| {
                found.push(tag);
                true
            });
            found.sort_unstable();
            let brute: Vec<u32> = (0..tris.len())
                .filter(|&i| {
                    let [a, b, c] = tris[i];
                    ray.hit_triangle(a, b, c, 0.0, f32::INFINITY).is_some()
                })
                .map(|i| i as u32)
                .collect();
            assert_eq!(found, brute, "ray {k}");
            // Interior rays meet both sheets.
            if (0.01..0.99).contains(&x) && (0.01..0.99).contains(&y) {
                assert!(!found.is_empty());
            }
        }
    }

    #[test]
    fn coincident_triangles_make_bounded_leaves() {
        let tris = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 1000];
        let bvh = Bvh::build(tris, vec![7; 1000]);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF));
        let ray = Ray::new(Vec3::new(0.2, 0.2, -1.0), Vec3::Z);
        let mut n = 0;
        bvh.for_each_hit(&ray, 0.0, 10.0, |_, _| {
            n += 1;
            true
        });
        assert_eq!(n, 1000);
    }
}
