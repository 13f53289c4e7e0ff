//! Integration rules on the reference cube [-1,1]^3 and the reference tetrahedron
//! {xi, eta, zeta >= 0, xi + eta + zeta <= 1} (volume 1/6).

/// Gauss–Legendre points and weights on [-1, 1] for n = 1..=5 (Abramowitz & Stegun, table 25.4).
pub(crate) fn gauss_legendre(n: usize) -> (&'static [f64], &'static [f64]) {
    const P1: [f64; 1] = [0.0];
    const W1: [f64; 1] = [2.0];
    const P2: [f64; 2] = [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8];
    const W2: [f64; 2] = [1.0, 1.0];
    const P3: [f64; 3] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
    const W3: [f64; 3] = [0.555_555_555_555_555_6, 0.888_888_888_888_888_9, 0.555_555_555_555_555_6];
    const P4: [f64; 4] = [-0.861_136_311_594_052_6, -0.339_981_043_584_856_3, 0.339_981_043_584_856_3, 0.861_136_311_594_052_6];
    const W4: [f64; 4] = [0.347_854_845_137_453_9, 0.652_145_154_862_546_1, 0.652_145_154_862_546_1, 0.347_854_845_137_453_9];
    const P5: [f64; 5] = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    const W5: [f64; 5] = [0.236_926_885_056_189_1, 0.478_628_670_499_366_5, 0.568_888_888_888_888_9, 0.478_628_670_499_366_5, 0.236_926_885_056_189_1];
    match n {
        1 => (&P1, &W1),
        2 => (&P2, &W2),
        3 => (&P3, &W3),
        4 => (&P4, &W4),
        _ => (&P5, &W5),
    }
}

/// A rule: points in natural coordinates and weights (the weights sum to the reference volume).
#[derive(Debug, Clone)]
pub(crate) struct Rule {
    /// points in natural coordinates
    pub points: Vec<[f64; 3]>,
    /// their weights
    pub weights: Vec<f64>,
}

/// Tensor-product Gauss rule on the cube, n points per direction (exact to degree 2n-1 in each
/// variable).
pub(crate) fn hex_rule(n: usize) -> Rule {
    let (p, w) = gauss_legendre(n);
    let mut points = Vec::with_capacity(n * n * n);
    let mut weights = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                points.push([p[i], p[j], p[k]]);
                weights.push(w[i] * w[j] * w[k]);
            }
        }
    }
    Rule { points, weights }
}

/// Tetrahedron rules.
/// - 1 point: centroid, exact for degree 1.
/// - 4 points: a = (5 + 3 sqrt 5)/20, b = (5 - sqrt 5)/20, exact for degree 2 (Zienkiewicz &
///   Taylor, The Finite Element Method vol. 1, table 5.4). This is the rule CalculiX and Abaqus
///   use for C3D10 stiffness.
/// - otherwise a collapsed (Duffy) Gauss product rule with (n+1) x n x n points, exact for
///   polynomials of degree 2n-2 on the tetrahedron: used for mass matrices (n = 3: degree 4,
///   enough for the Tet10 consistent mass).
pub(crate) fn tet_rule(kind: usize) -> Rule {
    match kind {
        1 => Rule { points: vec![[0.25, 0.25, 0.25]], weights: vec![1.0 / 6.0] },
        4 => {
            let a = (5.0 + 3.0 * 5f64.sqrt()) / 20.0;
            let b = (5.0 - 5f64.sqrt()) / 20.0;
            Rule { points: vec![[b, b, b], [a, b, b], [b, a, b], [b, b, a]], weights: vec![1.0 / 24.0; 4] }
        }
        n => collapsed_tet_rule(n),
    }
}

/// Collapsed rule: x = u, y = v (1-u), z = w (1-u)(1-v) maps the unit cube onto the tetrahedron,
/// Jacobian (1-u)^2 (1-v). A polynomial of degree p on the tetrahedron becomes degree p+2 in u,
/// p+1 in v and p in w, so n+1, n, n Gauss points integrate degree 2n-2 exactly.
fn collapsed_tet_rule(n: usize) -> Rule {
    let (pu, wu) = gauss_legendre(n + 1);
    let (pv, wv) = gauss_legendre(n);
    let mut points = Vec::new();
    let mut weights = Vec::new();
    for (i, &su) in pu.iter().enumerate() {
        let u = 0.5 * (su + 1.0);
        for (j, &sv) in pv.iter().enumerate() {
            let v = 0.5 * (sv + 1.0);
            for (k, &sw) in pv.iter().enumerate() {
                let w = 0.5 * (sw + 1.0);
                let x = u;
                let y = v * (1.0 - u);
                let z = w * (1.0 - u) * (1.0 - v);
                let jac = (1.0 - u) * (1.0 - u) * (1.0 - v);
                points.push([x, y, z]);
                weights.push(wu[i] * wv[j] * wv[k] * 0.125 * jac);
            }
        }
    }
    Rule { points, weights }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fact(n: u32) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    /// Integral of x^a y^b z^c over the unit tetrahedron = a! b! c! / (a+b+c+3)!
    /// (the Dirichlet integral).
    #[test]
    fn tet_rules_integrate_monomials_exactly() {
        for (rule, degree) in [(tet_rule(1), 1), (tet_rule(4), 2), (tet_rule(3), 4), (collapsed_tet_rule(4), 6)] {
            for a in 0..=degree {
                for b in 0..=(degree - a) {
                    for c in 0..=(degree - a - b) {
                        let exact = fact(a) * fact(b) * fact(c) / fact(a + b + c + 3);
                        let q: f64 = rule.points.iter().zip(&rule.weights).map(|(p, w)| w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32)).sum();
                        assert!((q - exact).abs() < 1e-14, "degree {degree} rule, x^{a} y^{b} z^{c}: {q} vs {exact}");
                    }
                }
            }
        }
    }

    #[test]
    fn gauss_legendre_integrates_degree_2n_minus_1() {
        for n in 1..=5 {
            let (p, w) = gauss_legendre(n);
            for d in 0..(2 * n) {
                let q: f64 = p.iter().zip(w).map(|(x, w)| w * x.powi(d as i32)).sum();
                let exact = if d % 2 == 1 { 0.0 } else { 2.0 / (d as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-14, "n={n} d={d}");
            }
        }
    }
}
