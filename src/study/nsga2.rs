//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002, docs/references.md): the
//! multi-objective genetic algorithm of a design study, on variables scaled to [0, 1].
//!
//! - Ranking: fast non-dominated sorting into fronts, with Deb's constraint domination (a
//!   feasible design dominates an infeasible one; of two infeasible designs the one with the
//!   smaller total violation dominates), then the crowding distance within each front.
//! - Parents: binary tournaments on (front, crowding distance).
//! - Children: simulated binary crossover (SBX, Deb and Agrawal 1995, bounded form;
//!   distribution index `eta_c`, probability `p_c` per pair, each variable crossed with
//!   probability 1/2) and polynomial mutation (Deb and Goyal 1996; index `eta_m`, probability
//!   1/n per variable).
//! - Survival: the best `N` of parents and children by front, then by crowding distance.
//!
//! Every random draw comes from the caller's generator, so that a seeded study proposes the
//! same children in every process (the shards of a cluster run agree without talking).

use rand::Rng;

/// One evaluated design as the algorithm sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// the variables scaled to [0, 1]
    pub x: Vec<f64>,
    /// the objectives, each to be minimised (a maximised response enters negated)
    pub f: Vec<f64>,
    /// total constraint violation (0: feasible); a failed design has +infinity
    pub violation: f64,
}

/// The algorithm's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// SBX distribution index (Deb 2002 use 20; larger keeps children nearer their parents)
    pub eta_c: f64,
    /// polynomial-mutation distribution index (Deb 2002 use 20)
    pub eta_m: f64,
    /// crossover probability per pair of parents (Deb 2002 use 0.9)
    pub p_c: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { eta_c: 20.0, eta_m: 20.0, p_c: 0.9 }
    }
}

/// Whether `a` dominates `b` under constraint domination.
pub fn dominates(a: &Point, b: &Point) -> bool {
    match (a.violation > 0.0, b.violation > 0.0) {
        (false, true) => true,
        (true, false) => false,
        (true, true) => a.violation < b.violation,
        (false, false) => a.f.iter().zip(&b.f).all(|(x, y)| x <= y) && a.f.iter().zip(&b.f).any(|(x, y)| x < y),
    }
}

/// The fronts of `pop`: indices, the non-dominated first (fast non-dominated sort).
pub fn fronts(pop: &[Point]) -> Vec<Vec<usize>> {
    let n = pop.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![vec![]; n];
    for i in 0..n {
        for j in 0..n {
            if i != j && dominates(&pop[i], &pop[j]) {
                dominates_list[i].push(j);
            } else if i != j && dominates(&pop[j], &pop[i]) {
                dominated_by[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates_list[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        out.push(std::mem::replace(&mut current, next));
    }
    out
}

/// The crowding distance of each member of `front` (same order): the boundary designs of each
/// objective get +infinity, the others the sum of their neighbours' gaps over the range.
pub fn crowding(pop: &[Point], front: &[usize]) -> Vec<f64> {
    let m = front.len();
    let mut d = vec![0.0; m];
    if m == 0 {
        return d;
    }
    for k in 0..pop[front[0]].f.len() {
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| pop[front[a]].f[k].total_cmp(&pop[front[b]].f[k]));
        let (lo, hi) = (pop[front[order[0]]].f[k], pop[front[order[m - 1]]].f[k]);
        d[order[0]] = f64::INFINITY;
        d[order[m - 1]] = f64::INFINITY;
        if hi > lo {
            for w in 1..m.saturating_sub(1) {
                d[order[w]] += (pop[front[order[w + 1]]].f[k] - pop[front[order[w - 1]]].f[k]) / (hi - lo);
            }
        }
    }
    d
}

/// Each member's (front number, crowding distance).
fn rank(pop: &[Point]) -> Vec<(usize, f64)> {
    let mut r = vec![(0, 0.0); pop.len()];
    for (fi, front) in fronts(pop).iter().enumerate() {
        for (i, c) in front.iter().zip(crowding(pop, front)) {
            r[*i] = (fi, c);
        }
    }
    r
}

/// The `n` survivors of `pop` (indices): whole fronts while they fit, then the most crowded-out
/// members of the next front.
pub fn select(pop: &[Point], n: usize) -> Vec<usize> {
    let mut out = Vec::with_capacity(n);
    for front in fronts(pop) {
        if out.len() + front.len() <= n {
            out.extend(&front);
            continue;
        }
        let c = crowding(pop, &front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| c[b].total_cmp(&c[a]).then(front[a].cmp(&front[b])));
        out.extend(order.iter().take(n - out.len()).map(|&i| front[i]));
        break;
    }
    out
}

/// `n` children of the population `pop` (variables in [0, 1]).
pub fn children(pop: &[Point], n: usize, s: &Settings, rng: &mut impl Rng) -> Vec<Vec<f64>> {
    let r = rank(pop);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (p1, p2) = (tournament(&r, rng), tournament(&r, rng));
        let (mut c1, mut c2) = (pop[p1].x.clone(), pop[p2].x.clone());
        if rng.random::<f64>() < s.p_c {
            sbx(&mut c1, &mut c2, s.eta_c, rng);
        }
        for c in [&mut c1, &mut c2] {
            mutate(c, s.eta_m, rng);
        }
        out.push(c1);
        if out.len() < n {
            out.push(c2);
        }
    }
    out
}

/// The better of two members drawn at random: the lower front, then the larger crowding
/// distance.
fn tournament(r: &[(usize, f64)], rng: &mut impl Rng) -> usize {
    let (a, b) = (rng.random_range(0..r.len()), rng.random_range(0..r.len()));
    let b_better = if r[a].0 != r[b].0 { r[b].0 < r[a].0 } else { r[b].1 > r[a].1 };
    if b_better { b } else { a }
}

/// Simulated binary crossover on [0, 1] (bounded form, Deb and Agrawal 1995).
fn sbx(a: &mut [f64], b: &mut [f64], eta: f64, rng: &mut impl Rng) {
    for i in 0..a.len() {
        if rng.random::<f64>() > 0.5 || (a[i] - b[i]).abs() < 1e-14 {
            continue;
        }
        let (y1, y2) = (a[i].min(b[i]), a[i].max(b[i]));
        let u: f64 = rng.random();
        let child = |beta: f64| {
            let alpha = 2.0 - beta.powf(-(eta + 1.0));
            let bq = if u <= 1.0 / alpha { (u * alpha).powf(1.0 / (eta + 1.0)) } else { (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0)) };
            bq
        };
        // the spread towards each bound limited by the distance to it
        let b1 = child(1.0 + 2.0 * y1 / (y2 - y1));
        let b2 = child(1.0 + 2.0 * (1.0 - y2) / (y2 - y1));
        let c1 = (0.5 * ((y1 + y2) - b1 * (y2 - y1))).clamp(0.0, 1.0);
        let c2 = (0.5 * ((y1 + y2) + b2 * (y2 - y1))).clamp(0.0, 1.0);
        if rng.random::<f64>() < 0.5 {
            (a[i], b[i]) = (c2, c1);
        } else {
            (a[i], b[i]) = (c1, c2);
        }
    }
}

/// Polynomial mutation on [0, 1] (Deb and Goyal 1996), each variable with probability 1/n.
fn mutate(x: &mut [f64], eta: f64, rng: &mut impl Rng) {
    let p = 1.0 / x.len() as f64;
    for v in x.iter_mut() {
        if rng.random::<f64>() >= p {
            continue;
        }
        let u: f64 = rng.random();
        let e = 1.0 / (eta + 1.0);
        let d = if u < 0.5 { (2.0 * u + (1.0 - 2.0 * u) * (1.0 - *v).powf(eta + 1.0)).powf(e) - 1.0 } else { 1.0 - (2.0 * (1.0 - u) + 2.0 * (u - 0.5) * v.powf(eta + 1.0)).powf(e) };
        *v = (*v + d).clamp(0.0, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn p(f: [f64; 2], violation: f64) -> Point {
        Point { x: vec![], f: f.to_vec(), violation }
    }

    /// Hand-checked: (1,3) and (2,2) and (3,1) are mutually non-dominated; (3,3) is dominated by
    /// (2,2); an infeasible design sits behind every feasible one.
    #[test]
    fn fronts_follow_constraint_domination() {
        let pop = [p([1.0, 3.0], 0.0), p([2.0, 2.0], 0.0), p([3.0, 1.0], 0.0), p([3.0, 3.0], 0.0), p([0.0, 0.0], 0.5), p([0.0, 0.0], f64::INFINITY)];
        assert_eq!(fronts(&pop), vec![vec![0, 1, 2], vec![3], vec![4], vec![5]]);
        let c = crowding(&pop, &[0, 1, 2]);
        assert!(c[0].is_infinite() && c[2].is_infinite());
        // (3-1)/2 + (3-1)/2 for the middle design
        assert!((c[1] - 2.0).abs() < 1e-12);
        assert_eq!(select(&pop, 4), vec![0, 1, 2, 3]);
    }

    /// ZDT1 (Zitzler, Deb and Thiele 2000; docs/references.md), 6 variables: the Pareto front is
    /// f2 = 1 - sqrt(f1) at x_2..x_n = 0. 40 designs for 60 generations come within 0.02 of it
    /// over the whole range of f1.
    #[test]
    fn zdt1_converges_to_its_known_front() {
        let eval = |x: Vec<f64>| {
            let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
            let f1 = x[0];
            Point { f: vec![f1, g * (1.0 - (f1 / g).sqrt())], x, violation: 0.0 }
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pop: Vec<Point> = (0..40).map(|_| eval((0..6).map(|_| rng.random()).collect())).collect();
        for _ in 0..60 {
            let kids: Vec<Point> = children(&pop, 40, &Settings::default(), &mut rng).into_iter().map(eval).collect();
            let all: Vec<Point> = pop.into_iter().chain(kids).collect();
            pop = select(&all, 40).into_iter().map(|i| all[i].clone()).collect();
        }
        let worst = pop.iter().map(|q| q.f[1] - (1.0 - q.f[0].sqrt())).fold(0.0, f64::max);
        let spread = pop.iter().map(|q| q.f[0]).fold(0.0, f64::max) - pop.iter().map(|q| q.f[0]).fold(1.0, f64::min);
        assert!(worst < 0.02, "farthest from the front {worst}");
        assert!(spread > 0.9, "f1 spread {spread}");
    }

    #[test]
    fn children_stay_in_the_unit_box() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let pop: Vec<Point> = (0..10).map(|i| Point { x: vec![i as f64 / 9.0, 1.0 - i as f64 / 9.0], f: vec![i as f64, -(i as f64)], violation: 0.0 }).collect();
        for c in children(&pop, 200, &Settings::default(), &mut rng) {
            assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?}");
        }
    }
}
