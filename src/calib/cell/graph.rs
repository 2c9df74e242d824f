//! The clasp graph: spanning trees, paths, the cycle basis.

use nalgebra::Isometry3;

use super::CellEdge;

pub(super) fn slot(reference: usize, robot: usize) -> Option<usize> {
    match robot.cmp(&reference) {
        std::cmp::Ordering::Less => Some(robot),
        std::cmp::Ordering::Equal => None,
        std::cmp::Ordering::Greater => Some(robot - 1),
    }
}

/// `r_from_s` of edge `e` for the robots it joins: its pairwise `probe_from_gripper` or the inverse.
pub(super) fn step(edge: &CellEdge, x: &Isometry3<f64>, from: usize) -> Isometry3<f64> {
    if from == edge.probe { *x } else { x.inverse() }
}

pub(super) fn other(edge: &CellEdge, r: usize) -> usize {
    if edge.probe == r { edge.gripper } else { edge.probe }
}

/// Shortest paths (edge count) from `start` over the edges `usable`, a robot's edges with the
/// most clasps first: the parent edge of each robot reached.
pub(super) fn bfs(n: usize, edges: &[CellEdge], start: usize, usable: &dyn Fn(usize) -> bool) -> Vec<Option<usize>> {
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut seen = vec![false; n];
    seen[start] = true;
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(r) = queue.pop_front() {
        let mut adjacent: Vec<usize> =
            (0..edges.len()).filter(|&e| usable(e) && (edges[e].probe == r || edges[e].gripper == r)).collect();
        adjacent.sort_by_key(|&e| (std::cmp::Reverse(edges[e].pairs.len()), e));
        for e in adjacent {
            let s = other(&edges[e], r);
            if !seen[s] {
                seen[s] = true;
                parent[s] = Some(e);
                queue.push_back(s);
            }
        }
    }
    parent
}

/// `start_from_robot` along the parent edges, or `None` when `robot` was not reached.
pub(super) fn compose(
    edges: &[CellEdge],
    estimates: &[Isometry3<f64>],
    parent: &[Option<usize>],
    start: usize,
    robot: usize,
) -> Option<Isometry3<f64>> {
    let mut x = Isometry3::identity();
    let mut r = robot;
    while r != start {
        let e = parent[r]?;
        let p = other(&edges[e], r);
        x = step(&edges[e], &estimates[e], p) * x;
        r = p;
    }
    Some(x)
}

/// The robots from `start` to `robot` along parent edges: (robots, edges), start first.
pub(super) fn path(
    edges: &[CellEdge],
    parent: &[Option<usize>],
    start: usize,
    robot: usize,
) -> (Vec<usize>, Vec<usize>) {
    let (mut rs, mut es) = (vec![robot], vec![]);
    let mut r = robot;
    while r != start {
        let Some(e) = parent[r] else { break };
        es.push(e);
        r = other(&edges[e], r);
        rs.push(r);
    }
    rs.reverse();
    es.reverse();
    (rs, es)
}

/// A loop: its robots in order and the edges between them.
pub(super) type Cycle = (Vec<usize>, Vec<usize>);

/// The fundamental cycles of a spanning tree over the edges `usable`.
pub(super) fn cycle_basis(
    n: usize,
    edges: &[CellEdge],
    reference: usize,
    usable: &dyn Fn(usize) -> bool,
) -> (Vec<Option<usize>>, Vec<Cycle>) {
    let parent = bfs(n, edges, reference, usable);
    let tree: Vec<usize> = parent.iter().flatten().copied().collect();
    let mut cycles = vec![];
    for e in (0..edges.len()).filter(|&e| usable(e) && !tree.contains(&e)) {
        let (u, v) = (edges[e].gripper, edges[e].probe);
        let (pu, eu) = path(edges, &parent, reference, u);
        let (pv, ev) = path(edges, &parent, reference, v);
        // Leave out the common prefix (down to the lowest common ancestor).
        let mut k = 0;
        while k + 1 < pu.len() && k + 1 < pv.len() && pu[k + 1] == pv[k + 1] {
            k += 1;
        }
        // Around: lca -> ... -> u, the edge u -> v, v -> ... -> lca.
        let mut robots: Vec<usize> = pu[k..].to_vec();
        let mut loop_edges: Vec<usize> = eu[k..].to_vec();
        loop_edges.push(e);
        let back: Vec<usize> = pv[k..].iter().rev().copied().collect();
        robots.extend(&back[..back.len() - 1]);
        loop_edges.extend(ev[k..].iter().rev());
        cycles.push((robots, loop_edges));
    }
    (parent, cycles)
}
