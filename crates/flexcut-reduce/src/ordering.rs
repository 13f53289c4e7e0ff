//! Fill-reducing orderings for the sparse LDL^T factorisation, chosen per matrix.
//!
//! Fill is what sets the cost of every factorisation and every triangular solve of the eigen
//! solver, and no one ordering is best on every shape of component, so up to three candidates
//! are computed on the graph of the mesh nodes (groups of consecutive DOFs at the same point;
//! single DOFs when no coordinates are known) and the one with the least predicted work is
//! taken:
//! - multilevel nested dissection, METIS 5 `METIS_NodeND` (Karypis and Kumar, "A fast and high
//!   quality multilevel scheme for partitioning irregular graphs", SIAM J. Sci. Comput. 20
//!   (1998)), built from its vendored source by `metis-sys`;
//! - geometric nested dissection (George, "Nested dissection of a regular finite element mesh",
//!   SIAM J. Numer. Anal. 10 (1973)): the nodes split recursively by a plane across the longest
//!   extent; needs the coordinates;
//! - approximate minimum degree (Amestoy, Davis and Duff, SIAM J. Matrix Anal. Appl. 17 (1996)),
//!   faer's implementation.
//!
//! The prediction is exact for the node graph (elimination tree and row subtrees, Liu, "The
//! role of elimination trees in sparse factorization", SIAM J. Matrix Anal. Appl. 11 (1990)),
//! expanded to DOFs by each node's DOF count: entries sum c_j, work sum c_j^2 over the DOF
//! columns j, c_j the column's entries; supernode amalgamation then changes both a little.

use flexcut_fe::sparse::SymPattern;

/// Leaf size (nodes) below which nested dissection stops.
const LEAF: usize = 24;

/// Smallest order worth ordering by hand: below it faer's own AMD is as good and free.
const MIN_ORDER: usize = 2000;

/// One candidate ordering with its predicted factor.
#[derive(Debug, Clone, serde::Serialize)]
pub struct OrderingCandidate {
    /// "metis", "geometric" or "amd"
    pub name: &'static str,
    /// predicted entries of L (before supernode amalgamation)
    pub entries: f64,
    /// predicted factorisation work sum c_j^2 [flop]
    pub flops: f64,
    /// time to compute the ordering and its prediction [s]
    pub seconds: f64,
}

/// The ordering a factorisation used and the candidates it was chosen from.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct OrderingReport {
    /// name of the chosen candidate ("faer-amd" for small matrices left to faer)
    pub chosen: &'static str,
    /// every candidate computed, in the order tried
    pub candidates: Vec<OrderingCandidate>,
}

/// Which candidates to compute: all by default; one to compare them on a real model (the
/// `--ordering` flag, tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrderingChoice {
    /// the least predicted work of all candidates
    #[default]
    Best,
    /// METIS only
    Metis,
    /// geometric nested dissection only (AMD when there are no coordinates)
    Geometric,
    /// AMD on the node graph only
    Amd,
}

impl std::str::FromStr for OrderingChoice {
    type Err = String;
    /// best, metis, geometric or amd (the `--ordering` flag's words).
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "best" => Ok(Self::Best),
            "metis" => Ok(Self::Metis),
            "geometric" => Ok(Self::Geometric),
            "amd" => Ok(Self::Amd),
            _ => Err(format!("{s}: expected best, metis, geometric or amd")),
        }
    }
}

/// The node graph: groups of DOFs, their adjacency (CSR, no self loops) and coordinates.
struct NodeGraph {
    /// first DOF of each group, and n at the end
    group_start: Vec<usize>,
    /// CSR of the adjacency of the groups (both directions, sorted)
    ptr: Vec<usize>,
    idx: Vec<u32>,
    coords: Option<Vec<[f64; 3]>>,
}

impl NodeGraph {
    fn n(&self) -> usize {
        self.group_start.len() - 1
    }
    fn adj(&self, g: usize) -> &[u32] {
        &self.idx[self.ptr[g]..self.ptr[g + 1]]
    }
    fn size(&self, g: usize) -> usize {
        self.group_start[g + 1] - self.group_start[g]
    }
}

fn node_graph(pattern: &SymPattern, dof_coords: Option<&[[f64; 3]]>) -> NodeGraph {
    let n = pattern.n;
    // groups: runs of consecutive DOFs with the same coordinates (a node's DOFs)
    let mut group_of = vec![0u32; n];
    let mut group_start = vec![0usize];
    for i in 1..n {
        if dof_coords.is_none_or(|c| c[i] != c[i - 1]) {
            group_start.push(i);
        }
        group_of[i] = (group_start.len() - 1) as u32;
    }
    group_start.push(n);
    let ng = group_start.len() - 1;
    let coords = dof_coords.map(|c| (0..ng).map(|g| c[group_start[g]]).collect());
    // node adjacency from the DOF pattern. Groups are runs of consecutive DOFs, so a pair of
    // groups gi > gj appears only in the lower-triangle columns of gj; a stamp per group pushes
    // it once per direction (pushing every DOF entry, 9 per pair for 3-DOF nodes, took most of
    // the ordering time and 300 MB on the 1M-DOF benchmark)
    let mut deg = vec![0usize; ng + 1];
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    let mut stamp = vec![u32::MAX; ng];
    for gj in 0..ng {
        for j in group_start[gj]..group_start[gj + 1] {
            for k in pattern.col_ptr[j] as usize..pattern.col_ptr[j + 1] as usize {
                let gi = group_of[pattern.row_idx[k] as usize] as usize;
                if gi != gj && stamp[gi] != gj as u32 {
                    stamp[gi] = gj as u32;
                    pairs.push((gi as u32, gj as u32));
                    deg[gi] += 1;
                    deg[gj] += 1;
                }
            }
        }
    }
    drop(stamp);
    drop(group_of);
    let mut ptr = vec![0usize; ng + 1];
    for g in 0..ng {
        ptr[g + 1] = ptr[g] + deg[g];
    }
    let mut fill = ptr[..ng].to_vec();
    let mut idx = vec![0u32; ptr[ng]];
    for (a, b) in pairs {
        idx[fill[a as usize]] = b;
        fill[a as usize] += 1;
        idx[fill[b as usize]] = a;
        fill[b as usize] += 1;
    }
    for g in 0..ng {
        idx[ptr[g]..ptr[g + 1]].sort_unstable();
    }
    NodeGraph { group_start, ptr, idx, coords }
}

/// Returns the forward permutation (new index -> old index) of the DOFs with the report of how
/// it was chosen, or None if the pattern is too small to gain anything (faer's AMD then).
pub(crate) fn choose(pattern: &SymPattern, dof_coords: Option<&[[f64; 3]]>, choice: OrderingChoice) -> Option<(Vec<u32>, OrderingReport)> {
    let n = pattern.n;
    if n < MIN_ORDER || dof_coords.is_some_and(|c| c.len() != n) {
        return None;
    }
    let graph = node_graph(pattern, dof_coords);
    let ng = graph.n();
    // very high degree nodes (interface nodes of rigid couplings) go last in every candidate:
    // they couple everything, and any ordering would number them last anyway
    let mut degs: Vec<usize> = (0..ng).map(|g| graph.adj(g).len()).collect();
    degs.sort_unstable();
    let median = degs[ng / 2].max(1);
    let heavy: Vec<bool> = (0..ng).map(|g| graph.adj(g).len() > 20 * median + 100).collect();
    let light: Vec<u32> = (0..ng as u32).filter(|&g| !heavy[g as usize]).collect();

    let attempt = |name: &'static str, f: &dyn Fn() -> Option<Vec<u32>>| {
        let t = std::time::Instant::now();
        let mut order = f()?;
        order.extend((0..ng as u32).filter(|&g| heavy[g as usize]));
        debug_assert_eq!(order.len(), ng);
        let (entries, flops) = predict(&graph, &order);
        Some((OrderingCandidate { name, entries, flops, seconds: t.elapsed().as_secs_f64() }, order))
    };
    let want = |c: OrderingChoice| choice == OrderingChoice::Best || choice == c;
    // METIS takes as long as the two others together: it runs on a second thread (each
    // ordering is sequential; the run is on the critical path of every modes and reduce job)
    let (metis, mut tried) = std::thread::scope(|scope| {
        let metis = want(OrderingChoice::Metis).then(|| scope.spawn(|| attempt("metis", &|| metis_order(&graph, &light))));
        let mut others: Vec<(OrderingCandidate, Vec<u32>)> = Vec::new();
        if want(OrderingChoice::Geometric) && graph.coords.is_some() {
            others.extend(attempt("geometric", &|| Some(geometric_order(&graph, &light))));
        }
        if want(OrderingChoice::Amd) || (choice != OrderingChoice::Best && others.is_empty() && metis.is_none()) {
            others.extend(attempt("amd", &|| amd_order(&graph, &light)));
        }
        (metis.and_then(|h| h.join().ok().flatten()), others)
    });
    if let Some(m) = metis {
        tried.insert(0, m);
    }
    if tried.is_empty() {
        // METIS failed on a matrix only it was asked for: AMD rather than no ordering
        tried.extend(attempt("amd", &|| amd_order(&graph, &light)));
    }
    let best = (0..tried.len()).min_by(|&a, &b| tried[a].0.flops.total_cmp(&tried[b].0.flops))?;
    let chosen = tried[best].0.name;
    let order = std::mem::take(&mut tried[best].1);
    let mut perm = Vec::with_capacity(n);
    for g in order {
        perm.extend(graph.group_start[g as usize] as u32..graph.group_start[g as usize + 1] as u32);
    }
    Some((perm, OrderingReport { chosen, candidates: tried.into_iter().map(|t| t.0).collect() }))
}

/// Predicted (entries, work) of L for the node order (new -> old group): the elimination tree
/// and the row subtrees of the node graph, each node's count weighted by its DOFs.
fn predict(graph: &NodeGraph, order: &[u32]) -> (f64, f64) {
    let ng = order.len();
    let mut rank = vec![0u32; ng];
    for (r, &g) in order.iter().enumerate() {
        rank[g as usize] = r as u32;
    }
    let none = u32::MAX;
    let mut parent = vec![none; ng];
    let mut visited = vec![none; ng];
    // DOFs of the rows below the node block in each node column
    let mut below = vec![0usize; ng];
    for j in 0..ng {
        let gj = order[j] as usize;
        let sj = graph.size(gj);
        visited[j] = j as u32;
        for &h in graph.adj(gj) {
            let mut i = rank[h as usize] as usize;
            if i >= j {
                continue;
            }
            // row j of L reaches the columns on the tree path from i up to j
            while visited[i] != j as u32 {
                visited[i] = j as u32;
                below[i] += sj;
                if parent[i] == none {
                    parent[i] = j as u32;
                }
                i = parent[i] as usize;
            }
        }
    }
    let (mut entries, mut flops) = (0.0, 0.0);
    for j in 0..ng {
        let s = graph.size(order[j] as usize);
        for d in 0..s {
            let c = (s - d + below[j]) as f64;
            entries += c;
            flops += c * c;
        }
    }
    (entries, flops)
}

/// The subgraph of `nodes` (CSR with local indices), for the external orderings.
fn subgraph(graph: &NodeGraph, nodes: &[u32]) -> (Vec<usize>, Vec<u32>) {
    let mut local = vec![u32::MAX; graph.n()];
    for (l, &g) in nodes.iter().enumerate() {
        local[g as usize] = l as u32;
    }
    let mut ptr = Vec::with_capacity(nodes.len() + 1);
    ptr.push(0usize);
    let mut idx = Vec::new();
    for &g in nodes {
        idx.extend(graph.adj(g as usize).iter().map(|&h| local[h as usize]).filter(|&l| l != u32::MAX));
        ptr.push(idx.len());
    }
    (ptr, idx)
}

/// METIS multilevel nested dissection of the light nodes (None if METIS reports an error or
/// the graph is too large for its 32-bit indices).
fn metis_order(graph: &NodeGraph, nodes: &[u32]) -> Option<Vec<u32>> {
    let (ptr, idx) = subgraph(graph, nodes);
    let nv = nodes.len();
    if nv == 0 || idx.len() > i32::MAX as usize {
        return None;
    }
    let mut xadj: Vec<i32> = ptr.iter().map(|&p| p as i32).collect();
    let mut adjncy: Vec<i32> = idx.iter().map(|&l| l as i32).collect();
    let mut nvtxs = nv as i32;
    let mut options = [0i32; metis_sys::METIS_NOPTIONS as usize];
    let mut perm = vec![0i32; nv];
    let mut iperm = vec![0i32; nv];
    // METIS's random number generator (GKlib's) is one global state that each call seeds: two
    // calls at once (threads of one process: tests, a library user) would share it and give
    // different orderings from run to run, so calls take turns
    static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _turn = METIS.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: METIS reads xadj (nv + 1), adjncy (xadj[nv]) and writes perm, iperm (nv); all
    // sized so above; the options array has METIS_NOPTIONS entries; vwgt NULL = unit weights
    let status = unsafe {
        metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
        metis_sys::METIS_NodeND(&mut nvtxs, xadj.as_mut_ptr(), adjncy.as_mut_ptr(), std::ptr::null_mut(), options.as_mut_ptr(), perm.as_mut_ptr(), iperm.as_mut_ptr())
    };
    if status != metis_sys::rstatus_et_METIS_OK as i32 {
        return None;
    }
    // METIS's perm is new -> old (its "perm" is our forward permutation)
    Some(perm.iter().map(|&l| nodes[l as usize]).collect())
}

/// faer's AMD on the light nodes.
fn amd_order(graph: &NodeGraph, nodes: &[u32]) -> Option<Vec<u32>> {
    use faer::sparse::linalg::amd;
    let (ptr, idx) = subgraph(graph, nodes);
    let nv = nodes.len();
    let ptr32: Vec<u32> = ptr.iter().map(|&p| u32::try_from(p).ok()).collect::<Option<_>>()?;
    let a = faer::sparse::SymbolicSparseColMatRef::new_checked(nv, nv, &ptr32, None, &idx);
    let mut perm = vec![0u32; nv];
    let mut inv = vec![0u32; nv];
    let mut buf = faer::dyn_stack::MemBuffer::try_new(amd::order_scratch::<u32>(nv, idx.len())).ok()?;
    amd::order(&mut perm, &mut inv, a, amd::Control::default(), faer::dyn_stack::MemStack::new(&mut buf)).ok()?;
    Some(perm.iter().map(|&l| nodes[l as usize]).collect())
}

/// Geometric nested dissection of the light nodes (the graph has coordinates).
fn geometric_order(graph: &NodeGraph, nodes: &[u32]) -> Vec<u32> {
    let ng = graph.n();
    let coords = graph.coords.as_deref().expect("coordinates");
    let mut order: Vec<u32> = Vec::with_capacity(ng);
    let mut side = vec![0u8; ng];
    let mut rank = vec![u32::MAX; ng];
    dissect(nodes.to_vec(), coords, graph, &mut side, &mut order, &mut rank);
    order
}

/// Best split of `nodes` along `axis`: nodes sorted by coordinate, candidate cut positions s
/// in the middle 30 %, separator = the nodes on one side with a neighbour on the other side.
/// Separator sizes for all s at once: a node of rank r whose neighbours reach up to rank
/// maxr is in the lower-side separator for every s in (r, maxr]; a difference array sums them.
/// Returns (cost, sorted nodes, cut position, separator taken from the lower side?).
fn best_split(nodes: &[u32], axis: usize, coords: &[[f64; 3]], adj: &NodeGraph, rank: &mut [u32]) -> (f64, Vec<u32>, usize, bool, usize) {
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
        for &h in adj.adj(g as usize) {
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

fn dissect(nodes: Vec<u32>, coords: &[[f64; 3]], adj: &NodeGraph, side: &mut [u8], order: &mut Vec<u32>, rank: &mut [u32]) {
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
    let touches = |g: u32, other: u8, side: &[u8]| adj.adj(g as usize).iter().any(|&h| side[h as usize] == other);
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

#[cfg(test)]
mod tests {
    use super::*;
    use flexcut_fe::generate;
    use flexcut_fe::mesh::{ElementKind, Material};
    use flexcut_fe::{AssemblyOptions, DofSystem, assemble};

    /// The pattern and DOF coordinates of a free Tet10 box.
    fn tet10_box(size: [f64; 3], cells: [usize; 3]) -> (SymPattern, Vec<[f64; 3]>) {
        let mesh = generate::box_mesh(ElementKind::Tet10, size, cells, [0.0; 3], Material::new("steel", 210e9, 0.3, 7850.0));
        let dofs = DofSystem::new(&mesh, vec![], &[]).unwrap();
        let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
        let coords = dofs.indep_coords(&mesh);
        ((*a.k.pattern).clone(), coords)
    }

    /// Entries and work of L by eliminating a dense boolean copy of the pattern in `perm`'s
    /// order: the definition the prediction must reproduce.
    fn dense_elimination(pattern: &SymPattern, perm: &[u32]) -> (f64, f64) {
        let n = pattern.n;
        let mut inv = vec![0usize; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old as usize] = new;
        }
        let mut a = vec![vec![false; n]; n];
        for j in 0..n {
            for k in pattern.col_ptr[j] as usize..pattern.col_ptr[j + 1] as usize {
                let (r, c) = (inv[pattern.row_idx[k] as usize], inv[j]);
                a[r.max(c)][r.min(c)] = true;
            }
        }
        let (mut entries, mut flops) = (0.0, 0.0);
        for j in 0..n {
            let rows: Vec<usize> = (j + 1..n).filter(|&i| a[i][j]).collect();
            for (x, &p) in rows.iter().enumerate() {
                for &q in &rows[..=x] {
                    a[p][q] = true;
                }
            }
            let c = (rows.len() + 1) as f64;
            entries += c;
            flops += c * c;
        }
        (entries, flops)
    }

    #[test]
    fn predicted_factor_equals_dense_elimination_for_every_candidate() {
        // 3-DOF nodes (groups from the coordinates): the node-level count expanded to DOFs
        let (p, xyz) = tet10_box([1.0, 0.3, 0.3], [8, 3, 3]);
        assert!(p.n > MIN_ORDER, "{}", p.n);
        for choice in [OrderingChoice::Metis, OrderingChoice::Geometric, OrderingChoice::Amd] {
            let (perm, report) = choose(&p, Some(&xyz), choice).unwrap();
            let c = &report.candidates[0];
            let (entries, flops) = dense_elimination(&p, &perm);
            assert_eq!((c.entries, c.flops), (entries, flops), "{}", c.name);
        }
        // single DOFs when no coordinates are known
        let (perm, report) = choose(&p, None, OrderingChoice::Metis).unwrap();
        let c = &report.candidates[0];
        assert_eq!((c.entries, c.flops), dense_elimination(&p, &perm));
    }

    #[test]
    fn the_chosen_ordering_is_a_permutation_with_the_least_predicted_work() {
        let (p, xyz) = tet10_box([1.0, 0.5, 0.1], [10, 5, 2]);
        let (perm, report) = choose(&p, Some(&xyz), OrderingChoice::Best).unwrap();
        let mut seen = vec![false; p.n];
        for &i in &perm {
            assert!(!std::mem::replace(&mut seen[i as usize], true), "DOF {i} twice");
        }
        assert!(seen.iter().all(|&s| s));
        let names: Vec<&str> = report.candidates.iter().map(|c| c.name).collect();
        assert_eq!(names, ["metis", "geometric", "amd"]);
        let least = report.candidates.iter().min_by(|a, b| a.flops.total_cmp(&b.flops)).unwrap();
        assert_eq!(report.chosen, least.name);
        // small matrices stay with faer's own AMD
        let (small, sxyz) = tet10_box([1.0, 1.0, 1.0], [2, 2, 2]);
        assert!(choose(&small, Some(&sxyz), OrderingChoice::Best).is_none());
    }

    /// METIS's random number generator is one global state: orderings computed by several
    /// threads at once differed from run to run (a factor test that analyses the same matrix
    /// twice saw different factors) until the calls took turns.
    #[test]
    fn metis_orderings_computed_at_once_on_several_threads_are_identical() {
        let (p, _) = tet10_box([1.0, 0.5, 0.1], [10, 5, 2]);
        let perms: Vec<Vec<u32>> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..4).map(|_| s.spawn(|| choose(&p, None, OrderingChoice::Metis).unwrap().0)).collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(perms.iter().all(|q| *q == perms[0]));
    }

    /// Issue 21: the geometric nested dissection cut unstructured meshes badly (443 GFlop for
    /// the factor of a 211k-DOF clamped Gmsh Tet10 bar of aspect ratio 10, METIS 249 GFlop): a
    /// plane through an unstructured mesh takes every node within an element of it, where a
    /// graph partitioner finds a thin separator. The bundled gyration platform (Gmsh, Tet10,
    /// ribs and bolt holes) shows it: 70.2 GFlop geometric, 28.5 GFlop METIS when measured.
    #[test]
    fn gyration_platform_ordering_needs_less_work_than_geometric_nested_dissection() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/gyration_platform/platform.msh");
        let opts = flexcut_fe::ReadOptions { default_material: Some(Material::new("steel", 210e9, 0.3, 7850.0)), ..Default::default() };
        let mesh = flexcut_fe::read_mesh(&path, &opts).unwrap();
        let dofs = DofSystem::new(&mesh, vec![], &[]).unwrap();
        let a = assemble(&mesh, &dofs, AssemblyOptions::default(), &|_| {}).unwrap();
        let (_, report) = choose(&a.k.pattern, Some(&dofs.indep_coords(&mesh)), OrderingChoice::Best).unwrap();
        let flops = |name: &str| report.candidates.iter().find(|c| c.name == name).unwrap().flops;
        assert_eq!(report.chosen, "metis", "{report:?}");
        assert!(flops("metis") < 0.6 * flops("geometric"), "{report:?}");
    }
}
