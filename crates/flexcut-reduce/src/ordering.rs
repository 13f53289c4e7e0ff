//! Fill-reducing orderings for the sparse LDL^T factorisation.
//!
//! Geometric nested dissection (George, "Nested dissection of a regular finite element mesh",
//! SIAM J. Numer. Anal. 10 (1973)): the mesh nodes are split recursively by a plane through the
//! median coordinate along the longest extent of their bounding box; the nodes on one side that
//! touch the other side form the separator and are numbered last. For 3D solid meshes this gives
//! much less fill than minimum degree (AMD), and fill is what sets the cost of every
//! factorisation and every triangular solve of the eigen solver.
//!
//! Works on nodes (groups of consecutive DOFs at the same point), then expands to DOFs.

use flexcut_fe::sparse::SymPattern;

/// Leaf size (nodes) below which nested dissection stops.
const LEAF: usize = 24;

/// Returns the forward permutation (new index -> old index) of the DOFs, or None if the pattern
/// is too small to gain anything.
pub(crate) fn nested_dissection(pattern: &SymPattern, dof_coords: &[[f64; 3]]) -> Option<Vec<u32>> {
    let n = pattern.n;
    if n < 2000 || dof_coords.len() != n {
        return None;
    }
    // groups: runs of consecutive DOFs with the same coordinates (a node's DOFs)
    let mut group_of = vec![0u32; n];
    let mut group_start = vec![0usize];
    for i in 1..n {
        if dof_coords[i] != dof_coords[i - 1] {
            group_start.push(i);
        }
        group_of[i] = (group_start.len() - 1) as u32;
    }
    group_start.push(n);
    let ng = group_start.len() - 1;
    let coords: Vec<[f64; 3]> = (0..ng).map(|g| dof_coords[group_start[g]]).collect();
    // node adjacency from the DOF pattern. Groups are runs of consecutive DOFs, so a pair of
    // groups gi > gj appears only in the lower-triangle columns of gj; a stamp per group pushes
    // it once per direction (pushing every DOF entry, 9 per pair for 3-DOF nodes, took most of
    // the ordering time and 300 MB on the 1M-DOF benchmark)
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); ng];
    let mut stamp = vec![u32::MAX; ng];
    for gj in 0..ng {
        for j in group_start[gj]..group_start[gj + 1] {
            for k in pattern.col_ptr[j] as usize..pattern.col_ptr[j + 1] as usize {
                let gi = group_of[pattern.row_idx[k] as usize] as usize;
                if gi != gj && stamp[gi] != gj as u32 {
                    stamp[gi] = gj as u32;
                    adj[gi].push(gj as u32);
                    adj[gj].push(gi as u32);
                }
            }
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    // very high degree nodes (interface nodes of rigid couplings) go last
    let mut degs: Vec<usize> = adj.iter().map(|a| a.len()).collect();
    degs.sort_unstable();
    let median = degs[ng / 2].max(1);
    let heavy: Vec<bool> = adj.iter().map(|a| a.len() > 20 * median + 100).collect();

    let mut order: Vec<u32> = Vec::with_capacity(ng);
    let mut side = vec![0u8; ng];
    let nodes: Vec<u32> = (0..ng as u32).filter(|&g| !heavy[g as usize]).collect();
    let mut rank = vec![u32::MAX; ng];
    dissect(nodes, &coords, &adj, &mut side, &mut order, &mut rank);
    order.extend((0..ng as u32).filter(|&g| heavy[g as usize]));
    debug_assert_eq!(order.len(), ng);
    let mut perm = Vec::with_capacity(n);
    for g in order {
        perm.extend(group_start[g as usize] as u32..group_start[g as usize + 1] as u32);
    }
    Some(perm)
}

/// Best split of `nodes` along `axis`: nodes sorted by coordinate, candidate cut positions s
/// in the middle 30 %, separator = the nodes on one side with a neighbour on the other side.
/// Separator sizes for all s at once: a node of rank r whose neighbours reach up to rank
/// maxr is in the lower-side separator for every s in (r, maxr]; a difference array sums them.
/// Returns (cost, sorted nodes, cut position, separator taken from the lower side?).
fn best_split(nodes: &[u32], axis: usize, coords: &[[f64; 3]], adj: &[Vec<u32>], rank: &mut [u32]) -> (f64, Vec<u32>, usize, bool, usize) {
    let n = nodes.len();
    let mut sorted = nodes.to_vec();
    sorted.sort_unstable_by(|&a, &b| coords[a as usize][axis].partial_cmp(&coords[b as usize][axis]).unwrap().then(a.cmp(&b)));
    for (r, &g) in sorted.iter().enumerate() {
        rank[g as usize] = r as u32;
    }
    let mut up = vec![0i64; n + 2];
    let mut down = vec![0i64; n + 2];
    for (r, &g) in sorted.iter().enumerate() {
        let mut maxr = r;
        let mut minr = r;
        for &h in &adj[g as usize] {
            let rh = rank[h as usize];
            if rh != u32::MAX {
                maxr = maxr.max(rh as usize);
                minr = minr.min(rh as usize);
            }
        }
        // lower-side separator for s in (r, maxr]
        if maxr > r {
            up[r + 1] += 1;
            up[maxr + 1] -= 1;
        }
        // upper-side separator for s in (minr, r]
        if minr < r {
            down[minr + 1] += 1;
            down[r + 1] -= 1;
        }
    }
    let lo = (n * 35) / 100;
    let hi = ((n * 65) / 100).max(lo + 1).min(n - 1);
    let mut best = (f64::INFINITY, n / 2, true, usize::MAX);
    let (mut cu, mut cd) = (0i64, 0i64);
    for s in 0..=hi {
        cu += up[s];
        cd += down[s];
        if s < lo.max(1) {
            continue;
        }
        // distinct coordinates on both sides of the cut only
        let (lower_side, size) = if cu <= cd { (true, cu as usize) } else { (false, cd as usize) };
        let imbalance = (s as f64 / n as f64 - 0.5).abs();
        let cost = size as f64 * (1.0 + 2.0 * imbalance);
        if cost < best.0 {
            best = (cost, s, lower_side, size);
        }
    }
    for &g in &sorted {
        rank[g as usize] = u32::MAX;
    }
    (best.0, sorted, best.1, best.2, best.3)
}

fn dissect(nodes: Vec<u32>, coords: &[[f64; 3]], adj: &[Vec<u32>], side: &mut [u8], order: &mut Vec<u32>, rank: &mut [u32]) {
    if nodes.len() <= LEAF {
        order.extend_from_slice(&nodes);
        return;
    }
    // try the three axes, keep the cheapest separator
    let mut best: Option<(f64, Vec<u32>, usize, bool)> = None;
    for axis in 0..3 {
        let (cost, sorted, s, lower, _) = best_split(&nodes, axis, coords, adj, rank);
        if best.as_ref().map(|b| cost < b.0).unwrap_or(true) {
            best = Some((cost, sorted, s, lower));
        }
    }
    let (_, sorted, cut, lower) = best.unwrap();

    // side: 1 = A (ranks < cut), 2 = B
    for (i, &g) in sorted.iter().enumerate() {
        side[g as usize] = if i < cut { 1 } else { 2 };
    }
    let touches = |g: u32, other: u8, side: &[u8]| adj[g as usize].iter().any(|&h| side[h as usize] == other);
    let sep: Vec<u32> = if lower { sorted[..cut].iter().copied().filter(|&g| touches(g, 2, side)).collect() } else { sorted[cut..].iter().copied().filter(|&g| touches(g, 1, side)).collect() };
    for &g in &sep {
        side[g as usize] = 3;
    }

    let a: Vec<u32> = sorted.iter().copied().filter(|&g| side[g as usize] == 1).collect();
    let b: Vec<u32> = sorted.iter().copied().filter(|&g| side[g as usize] == 2).collect();
    for &g in &sorted {
        side[g as usize] = 0;
    }
    if a.is_empty() || b.is_empty() {
        order.extend(a);
        order.extend(b);
        order.extend(sep);
        return;
    }
    dissect(a, coords, adj, side, order, rank);
    dissect(b, coords, adj, side, order, rank);
    order.extend(sep);
}
