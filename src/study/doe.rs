//! Designs of experiments on variables scaled to [0, 1]: the full grid of given levels, and
//! the Latin hypercube (McKay, Beckman and Conover 1979, docs/references.md): n samples, each
//! variable's range cut into n equal strata and every stratum sampled exactly once, the strata
//! paired at random between variables, each sample uniform within its stratum.

use rand::Rng;
use rand::seq::SliceRandom;

/// The product of each variable's levels (scaled values), the last variable varying fastest.
pub fn grid(levels: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = vec![vec![]];
    for l in levels {
        out = out.into_iter().flat_map(|row| l.iter().map(move |v| [row.clone(), vec![*v]].concat())).collect();
    }
    out
}

/// `n` Latin-hypercube samples of `dim` variables in [0, 1].
pub fn latin_hypercube(n: usize, dim: usize, rng: &mut impl Rng) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; dim]; n];
    for j in 0..dim {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(rng);
        for (i, s) in strata.into_iter().enumerate() {
            out[i][j] = (s as f64 + rng.random::<f64>()) / n as f64;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Every variable has exactly one sample in each of the n strata, inside [0, 1].
    #[test]
    fn latin_hypercube_samples_every_stratum_once() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2002);
        let n = 20;
        let s = latin_hypercube(n, 4, &mut rng);
        assert_eq!(s.len(), n);
        for j in 0..4 {
            let mut hit = vec![0; n];
            for x in &s {
                assert!((0.0..1.0).contains(&x[j]), "{}", x[j]);
                hit[(x[j] * n as f64) as usize] += 1;
            }
            assert!(hit.iter().all(|&h| h == 1), "variable {j}: {hit:?}");
        }
        // the same seed gives the same design
        let mut rng2 = rand_chacha::ChaCha8Rng::seed_from_u64(2002);
        assert_eq!(latin_hypercube(n, 4, &mut rng2), s);
    }

    #[test]
    fn the_grid_is_the_product_with_the_last_fastest() {
        let g = grid(&[vec![0.0, 1.0], vec![0.0, 0.5, 1.0]]);
        assert_eq!(g.len(), 6);
        assert_eq!((g[0].clone(), g[1].clone(), g[5].clone()), (vec![0.0, 0.0], vec![0.0, 0.5], vec![1.0, 1.0]));
    }
}
