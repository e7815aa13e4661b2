//! A patch's shadow triangles when its edges have segment counts of their own: the patch is
//! diced n × n inside, and each edge, whose count comes from the edge alone (so the patch on its
//! other side, computing the same, puts the same vertices on it and rays find no crack between
//! them), is joined to the inner grid by a strip of triangles.
//!
//! Vertices are numbered as the caller lays them out: the n × n grid's (n + 1)² vertices row
//! by row (vertex (i, j) at (u, v) = (i/n, j/n) is j·(n + 1) + i), then each edge's e + 1
//! vertices in order of increasing parameter, bottom (v = 0), right (u = 1), top (v = 1) and
//! left (u = 0). With every edge at n segments the triangles are the plain grid's and the edge
//! vertices are not used.

/// The bottom (v = 0), right (u = 1), top (v = 1) and left (u = 0) edges' segment counts.
pub type EdgeRates = [usize; 4];

/// Segments along each side of the inner grid for a patch asked for `n` inside: `n`, or at
/// least 2 when an edge differs (the strips then join the edges to the inner grid's ring).
pub fn inner_rate(n: usize, edges: EdgeRates) -> usize {
    if edges.iter().all(|&e| e == n) {
        n
    } else {
        n.max(2)
    }
}

/// The patch's triangles, counter-clockwise in (u, v), as indices into the vertex layout of the
/// module's doc, for `n` = [`inner_rate`] segments inside and `edges` along the edges.
pub fn triangles(n: usize, edges: EdgeRates) -> Vec<[u32; 3]> {
    let w = n + 1;
    let k = |i: usize, j: usize| (j * w + i) as u32;
    let mut out = Vec::new();
    let quads = |out: &mut Vec<[u32; 3]>, lo: usize, hi: usize| {
        for j in lo..hi {
            for i in lo..hi {
                out.push([k(i, j), k(i + 1, j), k(i, j + 1)]);
                out.push([k(i + 1, j), k(i + 1, j + 1), k(i, j + 1)]);
            }
        }
    };
    if edges.iter().all(|&e| e == n) {
        quads(&mut out, 0, n);
        return out;
    }
    // The inner grid: vertices 1..n−1 each way.
    quads(&mut out, 1, n - 1);
    let mut first = (w * w) as u32;
    for (side, &e) in edges.iter().enumerate() {
        // The inner ring's side facing this edge, in order of increasing parameter.
        let inner: Vec<u32> = (1..n)
            .map(|t| match side {
                0 => k(t, 1),
                1 => k(n - 1, t),
                2 => k(t, n - 1),
                _ => k(1, t),
            })
            .collect();
        let outer: Vec<u32> = (0..=e as u32).map(|t| first + t).collect();
        first += e as u32 + 1;
        // Zip the two rows: step along whichever has the nearer next vertex.
        let (mut a, mut b) = (0, 0);
        while a < e || b + 1 < inner.len() {
            let step_outer = b + 1 == inner.len()
                || (a < e && (a + 1) as f32 / e as f32 <= (b + 2) as f32 / n as f32);
            let t = if step_outer {
                a += 1;
                [outer[a - 1], outer[a], inner[b]]
            } else {
                b += 1;
                [outer[a], inner[b], inner[b - 1]]
            };
            // Bottom and right strips run counter-clockwise as built; top and left clockwise.
            out.push(if side < 2 { t } else { [t[0], t[2], t[1]] });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each vertex's (u, v) in the module's layout.
    fn uv(n: usize, edges: EdgeRates) -> Vec<(f32, f32)> {
        let mut p: Vec<(f32, f32)> = (0..(n + 1) * (n + 1))
            .map(|k| {
                (
                    (k % (n + 1)) as f32 / n as f32,
                    (k / (n + 1)) as f32 / n as f32,
                )
            })
            .collect();
        for (side, &e) in edges.iter().enumerate() {
            p.extend((0..=e).map(|t| {
                let t = t as f32 / e as f32;
                [(t, 0.0), (1.0, t), (t, 1.0), (0.0, t)][side]
            }));
        }
        p
    }

    #[test]
    fn stitched_patches_are_tiled_without_gaps_or_overlaps() {
        for n in 1..=6 {
            for edges in [
                [1, 1, 1, 1],
                [n, n, n, n],
                [1, 3, n, 2],
                [7, 1, 4, n],
                [2, 2, 5, 5],
            ] {
                let inner = inner_rate(n, edges);
                let p = uv(inner, edges);
                let tris = triangles(inner, edges);
                let mut area = 0.0;
                for t in &tris {
                    let [a, b, c] = t.map(|i| p[i as usize]);
                    let signed = 0.5 * ((b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1));
                    assert!(
                        signed > 0.0,
                        "n {n}, edges {edges:?}: {t:?} not counter-clockwise"
                    );
                    area += signed;
                }
                // Counter-clockwise triangles inside the square summing to its area tile it.
                assert!(
                    (area - 1.0).abs() < 1e-5,
                    "n {n}, edges {edges:?}: area {area}"
                );
                // Every edge segment is a side of exactly one triangle, so the edge's own
                // vertices are the patch's boundary.
                if edges != [n; 4] {
                    let mut first = (inner + 1) * (inner + 1);
                    for &e in &edges {
                        for s in 0..e {
                            let (a, b) = ((first + s) as u32, (first + s + 1) as u32);
                            let sides = tris
                                .iter()
                                .filter(|t| t.contains(&a) && t.contains(&b))
                                .count();
                            assert_eq!(sides, 1, "n {n}, edges {edges:?}, segment {s}");
                        }
                        first += e + 1;
                    }
                }
            }
        }
    }
}
