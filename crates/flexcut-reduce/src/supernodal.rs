//! Numeric supernodal LDL^T on faer's symbolic analysis, with the elimination tree's
//! independent subtrees factorised on parallel threads.
//!
//! Why not faer's own numeric routine: it visits the supernodes one after the other and
//! parallelises only inside each dense kernel. On a nested-dissection ordering most supernodes
//! below the top few separators are a few hundred columns wide, where two threads inside one
//! kernel gain little, so on the 1M-DOF benchmark plate (1 048 GFlop) it ran at 45 GFlop/s on
//! this 2-core machine whose dense GEMM reaches 110 GFlop/s. Here each subtree below a
//! balanced split of the tree runs sequentially on its own thread and only the top chain of
//! separators uses both threads inside its kernels.
//!
//! The algorithm is faer's left-looking supernodal LDL^T (no pivoting), and the factor is
//! written in faer's layout (supernode s: a column-major block of (c + r) x c values at
//! `col_ptr_for_val[s]`, unit lower L with D on the diagonal), so faer's solve and the inertia
//! count read it unchanged. The matrix entries are scattered straight into the factor through a
//! map built once per pattern (input entry -> supernode block offset), which replaces faer's
//! permuted copy of A (that copy was 476 MB of workspace on the benchmark plate).
//!
//! Each descendant update L_s[rows, cols] -= L_d,mid+bot D_d L_d,mid^T is one scattered GEMM
//! of faer's x86 kernel crate (private-gemm-x86, the kernel faer itself calls for this
//! update); without AVX2 it is a dense faer product followed by a scatter.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::prelude::*;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{MatMut, MatRef, Par, Spec};

/// Error of a numeric factorisation: the pivot of this column (permuted order) was zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ZeroPivot {
    pub column: usize,
}

/// Everything the numeric factorisation needs beyond faer's symbolic structure; built once
/// per pattern and ordering.
pub(crate) struct NumericPlan {
    /// first column of each supernode, then n
    begin: Vec<u32>,
    /// for supernode s, the supernodes d < s whose rows reach into s's columns (ascending)
    upd_ptr: Vec<usize>,
    upd: Vec<u32>,
    /// for supernode s, its input entries: source index into the lower-triangle values and
    /// the offset inside s's value block
    ent_ptr: Vec<usize>,
    ent_src: Vec<u32>,
    ent_dst: Vec<u32>,
    /// supernodal elimination tree
    child_ptr: Vec<usize>,
    child: Vec<u32>,
    roots: Vec<u32>,
    /// flops of each supernode's subtree (own factorisation included)
    subtree_flops: Vec<f64>,
    /// the two-thread split of the tree for the triangular solves (None: no balanced split)
    solve_split: Option<SolveSplit>,

    max_cols: usize,
    n: usize,
}

/// Minimum share of the smaller half for a split of the tree onto two thread groups (below it
/// the heavy half runs with all threads inside its kernels, the light one before it on one).
const BALANCE: f64 = 0.25;
/// Subtrees lighter than this are factorised sequentially without looking for a split [flop]
/// (a thread's start and its workspace cost more than such a subtree gains).
pub(crate) const SPLIT_MIN_FLOPS: f64 = 2e8;

/// How [`factorize`] runs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Config {
    /// threads to use
    pub threads: usize,
    /// use the AVX kernel crate for the updates where the CPU has it (false: the portable path)
    pub scattered_gemm: bool,
    /// see [`SPLIT_MIN_FLOPS`] [flop]
    pub split_min_flops: f64,
}

impl NumericPlan {
    /// `col_ptr`/`row_idx`: the lower triangle of A (CSC, original order); `inv[old] = new`
    /// the ordering of the symbolic analysis (None: identity).
    pub(crate) fn new(s: &SymbolicSupernodalCholesky<u32>, col_ptr: &[u32], row_idx: &[u32], inv: Option<&[u32]>) -> Option<Self> {
        let n = s.nrows();
        let ns = s.n_supernodes();
        // first column of every supernode and, last, n
        let begin: Vec<u32> = s.supernode_begin().iter().copied().chain(std::iter::once(n as u32)).collect();
        let sym = Pattern { begin: &begin, cpr: s.col_ptr_for_row_idx(), sri: s.row_idx(), nps: s.nnz_per_super() };
        let mut col_sn = vec![0u32; n];
        for k in 0..ns {
            for c in begin[k]..begin[k + 1] {
                col_sn[c as usize] = k as u32;
            }
        }
        let tree = Tree::build(&sym, &col_sn)?;
        let (child_ptr, child, roots) = children_of(&tree.parent);
        let place = entry_places(&sym, &col_sn, s.col_ptr_for_val(), col_ptr, row_idx, inv)?;
        let (ent_ptr, ent_src, ent_dst) = bucket_entries(&place, ns);
        let cpv = s.col_ptr_for_val();
        let subtree_flops = subtree_sums(&tree.parent, tree.own);
        // solve work is proportional to the factor entries of a subtree
        let ent = subtree_sums(&tree.parent, (0..ns).map(|k| (cpv[k + 1] - cpv[k]) as f64).collect());
        let mut plan = Self { begin, upd_ptr: tree.upd_ptr, upd: tree.upd, ent_ptr, ent_src, ent_dst, child_ptr, child, roots, subtree_flops, solve_split: None, max_cols: tree.max_cols, n };
        plan.solve_split = SolveSplit::find(&plan, &ent);
        Some(plan)
    }

    fn children(&self, s: usize) -> &[u32] {
        &self.child[self.child_ptr[s]..self.child_ptr[s + 1]]
    }

    /// All supernodes of the subtrees at `roots`, ascending.
    fn subtree_nodes(&self, roots: &[u32]) -> Vec<u32> {
        let mut nodes = Vec::new();
        let mut stack: Vec<u32> = roots.to_vec();
        while let Some(k) = stack.pop() {
            nodes.push(k);
            stack.extend_from_slice(self.children(k as usize));
        }
        nodes.sort_unstable();
        nodes
    }

    /// Whether the triangular solves can run on two threads (a balanced split of the tree).
    pub(crate) fn has_solve_split(&self) -> bool {
        self.solve_split.is_some()
    }
}

/// The supernodes in three sets for a two-thread triangular solve: two independent forests
/// `a` and `b` of about equal work, and `t`, everything else (the separators above them and
/// light subtrees beside that chain), each ascending.
struct SolveSplit {
    t: Vec<u32>,
    a: Vec<u32>,
    b: Vec<u32>,
    /// row ranges [begin, end) of the supernodes of `b`, merged, ascending
    b_rows: Vec<(usize, usize)>,
}

/// Greedy two-way partition of subtrees by their work `w` (heaviest first to the lighter side).
fn two_way(nodes: &[u32], w: &[f64]) -> (Vec<u32>, Vec<u32>) {
    let mut v = nodes.to_vec();
    v.sort_by(|x, y| w[*y as usize].total_cmp(&w[*x as usize]));
    let (mut a, mut b, mut wa, mut wb) = (Vec::new(), Vec::new(), 0.0, 0.0);
    for k in v {
        if wa <= wb {
            a.push(k);
            wa += w[k as usize];
        } else {
            b.push(k);
            wb += w[k as usize];
        }
    }
    (a, b)
}

/// Total work `w` of the subtrees at `nodes`.
fn weight_of(nodes: &[u32], w: &[f64]) -> f64 {
    nodes.iter().map(|&k| w[k as usize]).sum()
}

/// Whether both groups are non-empty and the lighter carries at least [`BALANCE`] of the work.
fn balanced(a: &[u32], b: &[u32], w: &[f64]) -> bool {
    let (wa, wb) = (weight_of(a, w), weight_of(b, w));
    !a.is_empty() && !b.is_empty() && wa.min(wb) >= BALANCE * (wa + wb)
}

impl SolveSplit {
    /// Walks down from the roots through the heaviest child until the children split into two
    /// groups that each carry at least [`BALANCE`] of the work (`w`: per-subtree work).
    fn find(plan: &NumericPlan, w: &[f64]) -> Option<Self> {
        let mut level: Vec<u32> = plan.roots.clone();
        let mut t_roots: Vec<u32> = Vec::new(); // light subtrees beside the chain
        let mut chain: Vec<u32> = Vec::new();
        for _ in 0..plan.begin.len() {
            let (a, b) = two_way(&level, w);
            if balanced(&a, &b, w) {
                let a = plan.subtree_nodes(&a);
                let b = plan.subtree_nodes(&b);
                let mut t = plan.subtree_nodes(&t_roots);
                t.extend_from_slice(&chain);
                t.sort_unstable();
                let mut b_rows: Vec<(usize, usize)> = Vec::new();
                for &k in &b {
                    let (lo, hi) = (plan.begin[k as usize] as usize, plan.begin[k as usize + 1] as usize);
                    match b_rows.last_mut() {
                        Some(last) if last.1 == lo => last.1 = hi,
                        _ => b_rows.push((lo, hi)),
                    }
                }
                return Some(Self { t, a, b, b_rows });
            }
            // the heaviest goes on down, the others stay on the main thread
            let heavy = *level.iter().max_by(|x, y| w[**x as usize].total_cmp(&w[**y as usize]))?;
            t_roots.extend(level.iter().copied().filter(|&k| k != heavy));
            chain.push(heavy);
            level = plan.children(heavy as usize).to_vec();
            if level.is_empty() {
                return None;
            }
        }
        None
    }
}

/// Supernode `k`'s place in the factor: columns b..b + nc, off-diagonal row pattern, and the
/// range of its (nc + pattern) x nc column-major value block.
struct Block<'a> {
    b: usize,
    nc: usize,
    pat: &'a [u32],
    vals: std::ops::Range<usize>,
}

impl<'a> Block<'a> {
    fn of(s: &'a SymbolicSupernodalCholesky<u32>, plan: &NumericPlan, k: usize) -> Self {
        let (cpr, cpv) = (s.col_ptr_for_row_idx(), s.col_ptr_for_val());
        let b = plan.begin[k] as usize;
        Block { b, nc: plan.begin[k + 1] as usize - b, pat: &s.row_idx()[cpr[k] as usize..][..s.nnz_per_super()[k] as usize], vals: cpv[k] as usize..cpv[k + 1] as usize }
    }

    /// Rows of the value block (diagonal block and pattern).
    fn nr(&self) -> usize {
        self.nc + self.pat.len()
    }

    /// (unit lower diagonal block with D on its diagonal, off-diagonal rows) of factor `l`.
    fn mats<'l>(&self, l: &'l [f64]) -> (MatRef<'l, f64>, MatRef<'l, f64>) {
        MatRef::from_column_major_slice(&l[self.vals.clone()], self.nr(), self.nc).split_at_row(self.nc)
    }
}

/// Per-thread workspace.
struct Ws {
    g2l: Vec<u32>,
    rows: Vec<u32>,
    cols: Vec<u32>,
    tmp: Vec<f64>,
    stack: MemBuffer,
}

impl Ws {
    fn new(n: usize, max_cols: usize) -> Self {
        let req = faer::linalg::cholesky::ldlt::factor::cholesky_in_place_scratch::<f64>(max_cols, Par::Seq, Default::default());
        Self { g2l: vec![u32::MAX; n], rows: Vec::new(), cols: Vec::new(), tmp: Vec::new(), stack: MemBuffer::new(req) }
    }
}

/// The matrix to factorise, as lower-triangle values on the plan's pattern.
#[derive(Clone, Copy)]
pub(crate) enum Values<'a> {
    Plain(&'a [f64]),
    /// K - sigma M
    Shifted {
        k: &'a [f64],
        m: &'a [f64],
        sigma: f64,
    },
}

impl Values<'_> {
    /// Number of values.
    pub(crate) fn len(&self) -> usize {
        match self {
            Values::Plain(a) => a.len(),
            Values::Shifted { k, m, .. } => k.len().min(m.len()),
        }
    }
}

#[derive(Clone, Copy)]
struct Shared {
    ptr: *mut f64,
    len: usize,
}
// SAFETY: threads write disjoint supernode blocks and read only blocks that are finished
// before they start (descendants; rayon::join orders the two)
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// The pointer (a method, so that closures capture the Sync wrapper, not the field).
    fn p(&self) -> *mut f64 {
        self.ptr
    }
}

struct Ctx<'a> {
    s: &'a SymbolicSupernodalCholesky<u32>,
    plan: &'a NumericPlan,
    a: Values<'a>,
    l: Shared,
    scattered_gemm: bool,
    split_min_flops: f64,
}

/// Factorises into `l` (faer's supernodal value layout, len = `s.len_val()`), the matrix whose
/// lower-triangle values are `a` (the pattern the plan was built with).
pub(crate) fn factorize(s: &SymbolicSupernodalCholesky<u32>, plan: &NumericPlan, a: Values<'_>, l: &mut [f64], cfg: Config) -> Result<(), ZeroPivot> {
    assert_eq!(l.len(), s.len_val());
    assert_eq!(plan.n, s.nrows());
    assert_eq!(a.len(), plan.ent_src.len());
    let ctx = Ctx { s, plan, a, l: Shared { ptr: l.as_mut_ptr(), len: l.len() }, scattered_gemm: cfg.scattered_gemm, split_min_flops: cfg.split_min_flops };
    let mut ws = Ws::new(plan.n, plan.max_cols);
    forest(&ctx, &plan.roots, cfg.threads.max(1), &mut ws)
}

fn weight(ctx: &Ctx<'_>, nodes: &[u32]) -> f64 {
    weight_of(nodes, &ctx.plan.subtree_flops)
}

/// All subtrees rooted at `roots` with `threads` threads.
fn forest(ctx: &Ctx<'_>, roots: &[u32], threads: usize, ws: &mut Ws) -> Result<(), ZeroPivot> {
    if roots.is_empty() {
        return Ok(());
    }
    if threads <= 1 || weight(ctx, roots) < ctx.split_min_flops {
        return sequential(ctx, roots, ws);
    }
    if roots.len() == 1 {
        // walk down the chain of single heavy children; the chain's nodes are factorised
        // last, deepest first, with all threads inside their kernels
        let mut chain = Vec::new();
        let mut cur = roots[0] as usize;
        loop {
            chain.push(cur as u32);
            let kids = ctx.plan.children(cur);
            if kids.is_empty() {
                break;
            }
            let (a, b) = two_way(kids, &ctx.plan.subtree_flops);
            if balanced(&a, &b, &ctx.plan.subtree_flops) {
                join(ctx, &a, &b, threads, ws)?;
                break;
            }
            // one child carries most of the work: the others first, on this thread
            let heavy = *kids.iter().max_by(|x, y| ctx.plan.subtree_flops[**x as usize].total_cmp(&ctx.plan.subtree_flops[**y as usize])).unwrap();
            let light: Vec<u32> = kids.iter().copied().filter(|&k| k != heavy).collect();
            if weight(ctx, &[heavy]) < ctx.split_min_flops {
                sequential(ctx, kids, ws)?;
                break;
            }
            sequential(ctx, &light, ws)?;
            cur = heavy as usize;
        }
        for &k in chain.iter().rev() {
            node(ctx, k as usize, Par::rayon(threads), ws)?;
        }
        return Ok(());
    }
    let (a, b) = two_way(roots, &ctx.plan.subtree_flops);
    if balanced(&a, &b, &ctx.plan.subtree_flops) {
        join(ctx, &a, &b, threads, ws)
    } else {
        // the heaviest alone with all threads, the rest before it on this thread
        let (heavy, light) = if weight(ctx, &a) >= weight(ctx, &b) { (a, b) } else { (b, a) };
        sequential(ctx, &light, ws)?;
        forest(ctx, &heavy, threads, ws)
    }
}

fn join(ctx: &Ctx<'_>, a: &[u32], b: &[u32], threads: usize, ws: &mut Ws) -> Result<(), ZeroPivot> {
    let ta = threads / 2;
    let tb = threads - ta;
    let (ra, rb) = rayon::join(
        || forest(ctx, a, ta.max(1), ws),
        || {
            let mut ws2 = Ws::new(ctx.plan.n, ctx.plan.max_cols);
            forest(ctx, b, tb.max(1), &mut ws2)
        },
    );
    ra.and(rb)
}

/// Every supernode of the subtrees at `roots`, in ascending order (children come before their
/// parents in an elimination-tree order), on this thread.
fn sequential(ctx: &Ctx<'_>, roots: &[u32], ws: &mut Ws) -> Result<(), ZeroPivot> {
    for k in ctx.plan.subtree_nodes(roots) {
        node(ctx, k as usize, Par::Seq, ws)?;
    }
    Ok(())
}

/// Assembles and factorises supernode `k` (its descendants are finished).
fn node(ctx: &Ctx<'_>, k: usize, par: Par, ws: &mut Ws) -> Result<(), ZeroPivot> {
    let plan = ctx.plan;
    let blk = Block::of(ctx.s, plan, k);
    let (b, nc, pat, nr) = (blk.b, blk.nc, blk.pat, blk.nr());
    let e = b + nc;
    let (v0, v1) = (blk.vals.start, blk.vals.end);
    assert!(v1 <= ctx.l.len && v1 - v0 == nr * nc);
    // SAFETY: block k is written by this call only (see Shared)
    let ls: &mut [f64] = unsafe { std::slice::from_raw_parts_mut(ctx.l.ptr.add(v0), v1 - v0) };
    ls.fill(0.0);
    let ents = plan.ent_ptr[k]..plan.ent_ptr[k + 1];
    let (src, dst) = (&plan.ent_src[ents.clone()], &plan.ent_dst[ents]);
    match ctx.a {
        Values::Plain(a) => src.iter().zip(dst).for_each(|(&i, &o)| ls[o as usize] += a[i as usize]),
        Values::Shifted { k: kv, m: mv, sigma } => src.iter().zip(dst).for_each(|(&i, &o)| ls[o as usize] += kv[i as usize] - sigma * mv[i as usize]),
    }
    for (i, &row) in pat.iter().enumerate() {
        ws.g2l[row as usize] = (nc + i) as u32;
    }
    let kernel_par = |m: usize, n: usize, d: usize| if m.saturating_mul(n).saturating_mul(d) > 32 * 32 * 32 { par } else { Par::Seq };
    for &d in &plan.upd[plan.upd_ptr[k]..plan.upd_ptr[k + 1]] {
        let dblk = Block::of(ctx.s, plan, d as usize);
        let (dc, dpat, dnr) = (dblk.nc, dblk.pat, dblk.nr());
        let (w0, w1) = (dblk.vals.start, dblk.vals.end);
        // SAFETY: d < k is a finished descendant, read only
        let ld: &[f64] = unsafe { std::slice::from_raw_parts(ctx.l.ptr.add(w0) as *const f64, w1 - w0) };
        let start = dpat.partition_point(|&r| (r as usize) < b);
        let mid = dpat[start..].partition_point(|&r| (r as usize) < e);
        let m = dpat.len() - start;
        ws.rows.clear();
        ws.rows.extend(dpat[start..].iter().map(|&r| if (r as usize) < e { r - b as u32 } else { ws.g2l[r as usize] }));
        ws.cols.clear();
        ws.cols.extend(dpat[start..start + mid].iter().map(|&r| r - b as u32));
        let kp = kernel_par(m, mid, dc);
        if !update_scattered(ctx.scattered_gemm, ls, nr, ld, dnr, dc, start, m, mid, &ws.rows, &ws.cols, kp) {
            update_portable(ls, nr, ld, dnr, dc, start, m, mid, &ws.rows, &ws.cols, &mut ws.tmp, kp);
        }
    }
    for &row in pat {
        ws.g2l[row as usize] = u32::MAX;
    }
    let lm = MatMut::from_column_major_slice_mut(ls, nr, nc);
    let (mut top, mut bot) = lm.split_at_row_mut(nc);
    let reg = LdltRegularization { dynamic_regularization_signs: None, dynamic_regularization_delta: 0.0, dynamic_regularization_epsilon: 0.0 };
    let params: Spec<LdltParams, f64> = Default::default();
    let stack = MemStack::new(&mut ws.stack);
    if let Err(faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index }) = faer::linalg::cholesky::ldlt::factor::cholesky_in_place(top.rb_mut(), reg, kernel_par(nc, nc, nc), stack, params) {
        return Err(ZeroPivot { column: b + index });
    }
    // faer's layout: the strict upper part of the diagonal block is zero
    for j in 1..nc {
        for i in 0..j {
            top[(i, j)] = 0.0;
        }
    }
    if !pat.is_empty() {
        faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place(top.rb(), bot.rb_mut().transpose_mut(), kernel_par(pat.len(), nc, nc));
        for j in 0..nc {
            let dinv = 1.0 / top[(j, j)];
            for x in bot.rb_mut().col_mut(j).iter_mut() {
                *x *= dinv;
            }
        }
    }
    Ok(())
}

/// L_s[rows, cols] -= L_d[start.., :] D_d L_d[start..start+mid, :]^T (lower part) by one
/// scattered GEMM. False when the CPU or build has no such kernel.
#[allow(clippy::too_many_arguments)]
fn update_scattered(enabled: bool, ls: &mut [f64], nr: usize, ld: &[f64], dnr: usize, dc: usize, start: usize, m: usize, mid: usize, rows: &[u32], cols: &[u32], par: Par) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use private_gemm_x86 as pg;
        if !enabled {
            return false;
        }
        let feat = if std::arch::is_x86_feature_detected!("avx512f") {
            pg::InstrSet::Avx512
        } else if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            pg::InstrSet::Avx256
        } else {
            return false;
        };
        if m == 0 || mid == 0 {
            return true;
        }
        assert!(rows.len() == m && cols.len() == mid);
        assert!(dnr * dc <= ld.len() && dc + start + m <= dnr);
        assert!(rows.iter().all(|&r| (r as usize) < nr) && cols.iter().all(|&c| (c as usize) * nr < ls.len()));
        let alpha = -1.0f64;
        let threads = match par {
            Par::Seq => 1,
            Par::Rayon(t) => t.get(),
        };
        // SAFETY: all indices were checked above against the two blocks; A = rows dc+start..
        // of L_d (column-major, stride dnr), B = the mid rows of L_d transposed, D = L_d's
        // diagonal (stride dnr + 1)
        unsafe {
            let base = ld.as_ptr().add(dc + start);
            pg::gemm(
                pg::DType::F64,
                pg::IType::U32,
                feat,
                m,
                mid,
                dc,
                ls.as_mut_ptr() as *mut (),
                1,
                nr as isize,
                rows.as_ptr() as *const (),
                cols.as_ptr() as *const (),
                pg::DstKind::Lower,
                pg::Accum::Add,
                base as *const (),
                1,
                dnr as isize,
                false,
                ld.as_ptr() as *const (),
                (dnr + 1) as isize,
                base as *const (),
                dnr as isize,
                1,
                false,
                &raw const alpha as *const (),
                threads,
            );
        }
        true
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (enabled, ls, nr, ld, dnr, dc, start, m, mid, rows, cols, par);
        false
    }
}

/// The same update as [`update_scattered`] through a dense product and a scatter.
#[allow(clippy::too_many_arguments)]
fn update_portable(ls: &mut [f64], nr: usize, ld: &[f64], dnr: usize, dc: usize, start: usize, m: usize, mid: usize, rows: &[u32], cols: &[u32], tmp: &mut Vec<f64>, par: Par) {
    if m == 0 || mid == 0 {
        return;
    }
    let ldm = MatRef::from_column_major_slice(&ld[..dnr * dc], dnr, dc);
    let a = ldm.subrows(dc + start, m);
    let bm = ldm.subrows(dc + start, mid);
    // A D: scale the columns
    let ad = faer::Mat::<f64>::from_fn(m, dc, |i, j| a[(i, j)] * ldm[(j, j)]);
    tmp.clear();
    tmp.resize(m * mid, 0.0);
    let mut t = MatMut::from_column_major_slice_mut(&mut tmp[..], m, mid);
    faer::linalg::matmul::matmul(t.rb_mut(), faer::Accum::Replace, ad.as_ref(), bm.transpose(), 1.0, par);
    for (j, &cj) in cols.iter().enumerate() {
        for (i, &ri) in rows.iter().enumerate() {
            if ri >= cj {
                ls[ri as usize + cj as usize * nr] -= t[(i, j)];
            }
        }
    }
}

/// Reusable buffers of [`solve_in_place`] (n x k each; kept so that a Lanczos run does not
/// fault in fresh pages every step).
#[derive(Default)]
pub(crate) struct SolveWork {
    x: Vec<f64>,
    xb: Vec<f64>,
    tmp_a: Vec<f64>,
    tmp_b: Vec<f64>,
}

/// One supernode's forward step on the permuted right-hand sides `x` (column-major, leading
/// dimension n, k columns): y_s = L_ss^-1 x_s, x_pattern -= L_ps y_s, then z_s = D_s^-1 y_s.
///
/// # Safety
/// `x` points to n x k values; rows of supernode `k_sn` and of its pattern are not accessed by
/// any other thread meanwhile.
unsafe fn forward_node(s: &SymbolicSupernodalCholesky<u32>, plan: &NumericPlan, l: &[f64], k_sn: usize, x: *mut f64, n: usize, k: usize, tmp: &mut Vec<f64>) {
    let blk = Block::of(s, plan, k_sn);
    let (b, nc, pat) = (blk.b, blk.nc, blk.pat);
    let (top, bot) = blk.mats(l);
    // SAFETY: rows b..e of every column, inside the n x k block, owned by this call
    let mut xs = unsafe { MatMut::from_raw_parts_mut(x.add(b), nc, k, 1, n as isize) };
    faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place(top, xs.rb_mut(), Par::Seq);
    if !pat.is_empty() {
        let r = pat.len();
        tmp.clear();
        tmp.resize(r * k, 0.0);
        let mut t = MatMut::from_column_major_slice_mut(&mut tmp[..], r, k);
        faer::linalg::matmul::matmul(t.rb_mut(), faer::Accum::Replace, bot, xs.rb(), 1.0, Par::Seq);
        for j in 0..k {
            for (i, &row) in pat.iter().enumerate() {
                // SAFETY: row < n, j < k; the pattern rows are this call's (see above)
                unsafe { *x.add(row as usize + j * n) -= t[(i, j)] };
            }
        }
    }
    for j in 0..k {
        for i in 0..nc {
            xs[(i, j)] /= top[(i, i)];
        }
    }
}

/// One supernode's backward step: x_s -= L_ps^T x_pattern, then x_s = L_ss^-T x_s.
///
/// # Safety
/// As [`forward_node`], except that the pattern rows (final values of ancestors) are only read.
unsafe fn backward_node(s: &SymbolicSupernodalCholesky<u32>, plan: &NumericPlan, l: &[f64], k_sn: usize, x: *mut f64, n: usize, k: usize, tmp: &mut Vec<f64>) {
    let blk = Block::of(s, plan, k_sn);
    let (b, nc, pat) = (blk.b, blk.nc, blk.pat);
    let (top, bot) = blk.mats(l);
    if !pat.is_empty() {
        let r = pat.len();
        tmp.clear();
        tmp.resize(r * k, 0.0);
        for j in 0..k {
            for (i, &row) in pat.iter().enumerate() {
                // SAFETY: row < n, j < k; read only
                tmp[i + j * r] = unsafe { *x.add(row as usize + j * n) };
            }
        }
    }
    // SAFETY: rows b..e of every column, owned by this call
    let mut xs = unsafe { MatMut::from_raw_parts_mut(x.add(b), nc, k, 1, n as isize) };
    if !pat.is_empty() {
        let t = MatRef::from_column_major_slice(&tmp[..], pat.len(), k);
        faer::linalg::matmul::matmul(xs.rb_mut(), faer::Accum::Add, bot.transpose(), t, -1.0, Par::Seq);
    }
    faer::linalg::triangular_solve::solve_unit_upper_triangular_in_place(top.transpose(), xs.rb_mut(), Par::Seq);
}

/// Solves L D L^T x = P b in place for the columns of `rhs` (P the analysis' ordering,
/// `fwd[new] = old`), with the two forests of the plan's split on two threads when `parallel`
/// (each thread then reads only its half of the factor, where the column-split solve read all
/// of it once per thread: the solves are memory-bound). Same values as faer's supernodal solve
/// up to rounding.
pub(crate) fn solve_in_place(s: &SymbolicSupernodalCholesky<u32>, plan: &NumericPlan, l: &[f64], fwd: Option<&[u32]>, mut rhs: MatMut<'_, f64>, work: &mut SolveWork, parallel: bool) {
    let n = plan.n;
    let k = rhs.ncols();
    assert_eq!(rhs.nrows(), n);
    assert_eq!(l.len(), s.len_val());
    if n == 0 || k == 0 {
        return;
    }
    let SolveWork { x, xb, tmp_a, tmp_b } = work;
    x.resize(n * k, 0.0);
    for j in 0..k {
        let col = &mut x[j * n..(j + 1) * n];
        match fwd {
            Some(f) => col.iter_mut().zip(f).for_each(|(v, &o)| *v = rhs[(o as usize, j)]),
            None => col.iter_mut().enumerate().for_each(|(i, v)| *v = rhs[(i, j)]),
        }
    }
    let ns = s.n_supernodes();
    let px = Shared { ptr: x.as_mut_ptr(), len: x.len() };
    match (&plan.solve_split, parallel) {
        (Some(sp), true) => {
            // forward: forest b works on its own copy (its rows, zeros elsewhere) so that both
            // forests can subtract into the rows of their common ancestors
            xb.clear();
            xb.resize(n * k, 0.0);
            for j in 0..k {
                for &(lo, hi) in &sp.b_rows {
                    xb[j * n + lo..j * n + hi].copy_from_slice(&x[j * n + lo..j * n + hi]);
                }
            }
            let pb = Shared { ptr: xb.as_mut_ptr(), len: xb.len() };
            rayon::join(
                || {
                    for &q in &sp.a {
                        // SAFETY: forest a touches its own rows and its ancestors' rows of x only
                        unsafe { forward_node(s, plan, l, q as usize, px.p(), n, k, tmp_a) };
                    }
                },
                || {
                    for &q in &sp.b {
                        // SAFETY: forest b works in its own buffer xb
                        unsafe { forward_node(s, plan, l, q as usize, pb.p(), n, k, tmp_b) };
                    }
                },
            );
            // b's rows are final in xb; elsewhere xb holds b's contributions (zero outside
            // the ancestors)
            for j in 0..k {
                let (xc, bc) = (&mut x[j * n..(j + 1) * n], &xb[j * n..(j + 1) * n]);
                let mut at = 0;
                for &(lo, hi) in &sp.b_rows {
                    xc[at..lo].iter_mut().zip(&bc[at..lo]).for_each(|(v, d)| *v += d);
                    xc[lo..hi].copy_from_slice(&bc[lo..hi]);
                    at = hi;
                }
                xc[at..].iter_mut().zip(&bc[at..]).for_each(|(v, d)| *v += d);
            }
            for &q in &sp.t {
                // SAFETY: one thread
                unsafe { forward_node(s, plan, l, q as usize, px.p(), n, k, tmp_a) };
            }
            for &q in sp.t.iter().rev() {
                // SAFETY: one thread
                unsafe { backward_node(s, plan, l, q as usize, px.p(), n, k, tmp_a) };
            }
            rayon::join(
                || {
                    for &q in sp.a.iter().rev() {
                        // SAFETY: writes rows of forest a only, reads rows of its ancestors (final)
                        unsafe { backward_node(s, plan, l, q as usize, px.p(), n, k, tmp_a) };
                    }
                },
                || {
                    for &q in sp.b.iter().rev() {
                        // SAFETY: as above, for forest b
                        unsafe { backward_node(s, plan, l, q as usize, px.p(), n, k, tmp_b) };
                    }
                },
            );
        }
        _ => {
            for q in 0..ns {
                // SAFETY: one thread
                unsafe { forward_node(s, plan, l, q, px.p(), n, k, tmp_a) };
            }
            for q in (0..ns).rev() {
                // SAFETY: one thread
                unsafe { backward_node(s, plan, l, q, px.p(), n, k, tmp_a) };
            }
        }
    }
    let _ = px.len;
    for j in 0..k {
        let col = &x[j * n..(j + 1) * n];
        match fwd {
            Some(f) => col.iter().zip(f).for_each(|(v, &o)| rhs[(o as usize, j)] = *v),
            None => col.iter().enumerate().for_each(|(i, v)| rhs[(i, j)] = *v),
        }
    }
}

/// The symbolic factor's row pattern per supernode.
struct Pattern<'a> {
    begin: &'a [u32],
    cpr: &'a [u32],
    sri: &'a [u32],
    nps: &'a [u32],
}

impl Pattern<'_> {
    /// The rows below supernode k's diagonal block.
    fn rows(&self, k: usize) -> &[u32] {
        &self.sri[self.cpr[k] as usize..][..self.nps[k] as usize]
    }
    fn n_cols(&self, k: usize) -> usize {
        (self.begin[k + 1] - self.begin[k]) as usize
    }
}

/// The supernodal elimination tree: parents, the descendants updating each supernode (CSR),
/// each supernode's own flops and the widest supernode.
struct Tree {
    parent: Vec<u32>,
    upd_ptr: Vec<usize>,
    upd: Vec<u32>,
    own: Vec<f64>,
    max_cols: usize,
}

impl Tree {
    /// None when the order is not an elimination-tree order (faer then factors).
    fn build(sym: &Pattern<'_>, col_sn: &[u32]) -> Option<Self> {
        let ns = sym.begin.len() - 1;
        // descendants per supernode: rows of d are sorted, so equal supernodes are adjacent
        let mut cnt = vec![0usize; ns + 1];
        let mut parent = vec![u32::MAX; ns];
        let mut own = vec![0.0f64; ns];
        let mut max_cols = 0;
        for d in 0..ns {
            let p = sym.rows(d);
            let c = sym.n_cols(d) as f64;
            let r = p.len() as f64;
            own[d] = c * c * c / 3.0 + c * c * r + c * r * r;
            max_cols = max_cols.max(sym.n_cols(d));
            let mut last = u32::MAX;
            for &row in p {
                let t = col_sn[row as usize];
                if t != last {
                    if t as usize <= d {
                        return None;
                    }
                    cnt[t as usize + 1] += 1;
                    last = t;
                }
            }
            if let Some(&row) = p.first() {
                parent[d] = col_sn[row as usize];
            }
        }
        for k in 0..ns {
            cnt[k + 1] += cnt[k];
        }
        let upd_ptr = cnt.clone();
        let mut upd = vec![0u32; upd_ptr[ns]];
        let mut fill = cnt;
        for d in 0..ns {
            let mut last = u32::MAX;
            for &row in sym.rows(d) {
                let t = col_sn[row as usize];
                if t != last {
                    upd[fill[t as usize]] = d as u32;
                    fill[t as usize] += 1;
                    last = t;
                }
            }
        }
        Some(Self { parent, upd_ptr, upd, own, max_cols })
    }
}

/// The children of every supernode (CSR) and the roots.
fn children_of(parent: &[u32]) -> (Vec<usize>, Vec<u32>, Vec<u32>) {
    let ns = parent.len();
    let mut ccnt = vec![0usize; ns + 1];
    let mut roots = Vec::new();
    for d in 0..ns {
        if parent[d] == u32::MAX {
            roots.push(d as u32);
        } else {
            ccnt[parent[d] as usize + 1] += 1;
        }
    }
    for k in 0..ns {
        ccnt[k + 1] += ccnt[k];
    }
    let child_ptr = ccnt.clone();
    let mut child = vec![0u32; child_ptr[ns]];
    let mut cf = ccnt;
    for d in 0..ns {
        if parent[d] != u32::MAX {
            child[cf[parent[d] as usize]] = d as u32;
            cf[parent[d] as usize] += 1;
        }
    }
    (child_ptr, child, roots)
}

/// Each value summed with its subtree's (children before parents in the order).
fn subtree_sums(parent: &[u32], mut v: Vec<f64>) -> Vec<f64> {
    for d in 0..parent.len() {
        if parent[d] != u32::MAX {
            v[parent[d] as usize] += v[d];
        }
    }
    v
}

/// Where each input entry (lower triangle after the permutation `inv`) goes: its supernode and
/// the offset in the supernode's column-major block. None: an entry outside the symbolic
/// pattern.
fn entry_places(sym: &Pattern<'_>, col_sn: &[u32], cpv: &[u32], col_ptr: &[u32], row_idx: &[u32], inv: Option<&[u32]>) -> Option<Vec<(u32, u32)>> {
    use rayon::prelude::*;
    let n = col_sn.len();
    let begin = sym.begin;
    let nnz = col_ptr[n] as usize;
    let mut place = vec![(0u32, 0u32); nnz];
    let mut bad = std::sync::atomic::AtomicBool::new(false);
    place.par_chunks_mut(1 << 16).enumerate().for_each(|(ci, chunk)| {
        let e0 = ci << 16;
        // the column of the first entry of the chunk, then walk
        let mut j = col_ptr.partition_point(|&p| p as usize <= e0) - 1;
        for (k, out) in chunk.iter_mut().enumerate() {
            let e = e0 + k;
            while col_ptr[j + 1] as usize <= e {
                j += 1;
            }
            let i = row_idx[e] as usize;
            let (pi, pj) = match inv {
                Some(v) => (v[i] as usize, v[j] as usize),
                None => (i, j),
            };
            let (r, c) = if pi >= pj { (pi, pj) } else { (pj, pi) };
            let sn = col_sn[c] as usize;
            let (b, e_) = (begin[sn] as usize, begin[sn + 1] as usize);
            let nc = e_ - b;
            let p = sym.rows(sn);
            let local = if r < e_ {
                r - b
            } else {
                match p.binary_search(&(r as u32)) {
                    Ok(x) => nc + x,
                    Err(_) => {
                        bad.store(true, std::sync::atomic::Ordering::Relaxed);
                        0
                    }
                }
            };
            let nr = nc + p.len();
            let off = (c - b) * nr + local;
            debug_assert!(off < (cpv[sn + 1] - cpv[sn]) as usize);
            *out = (sn as u32, off as u32);
        }
    });
    if *bad.get_mut() {
        return None;
    }
    Some(place)
}

/// The input entries grouped by supernode (CSR): source index and destination offset.
fn bucket_entries(place: &[(u32, u32)], ns: usize) -> (Vec<usize>, Vec<u32>, Vec<u32>) {
    let mut ecnt = vec![0usize; ns + 1];
    for &(sn, _) in place {
        ecnt[sn as usize + 1] += 1;
    }
    for k in 0..ns {
        ecnt[k + 1] += ecnt[k];
    }
    let ent_ptr = ecnt.clone();
    let mut ent_src = vec![0u32; place.len()];
    let mut ent_dst = vec![0u32; place.len()];
    let mut ef = ecnt;
    for (e, &(sn, off)) in place.iter().enumerate() {
        let q = ef[sn as usize];
        ent_src[q] = e as u32;
        ent_dst[q] = off;
        ef[sn as usize] += 1;
    }
    (ent_ptr, ent_src, ent_dst)
}
