//! The sums over a secular function's poles that each of its evaluations is
//! made of, Σ_j w_j(z) c_pj and Σ_j w'_j(z) c_pj with real coefficients c and
//! complex weights (1/(z − pole) and its square), for all of an Aberth
//! sweep's points at once. Each point's weights are written as four real rows
//! (Re and Im of w, then of w'), the points in chunks small enough to stay
//! in cache, and each chunk's sums are one real matrix product with the
//! coefficients: faer's SIMD kernels instead of a scalar complex loop per
//! point and pole.

use faer::linalg::matmul::matmul;
use faer::{c64, Accum, Mat, MatRef, Par};
use rayon::prelude::*;

/// Points per chunk: 4 × 8 weight rows of a 1704-pole base are 436 kB, half
/// of this machine's L2 cache per core.
const CHUNK: usize = 8;

/// The real coefficients of a set of pole sums: row p holds the coefficients
/// of sum p, one column per weight.
pub struct PoleSums {
    coefficients: Mat<f64>,
}

/// A point's weights, each of one entry per coefficient column: Re w, Im w,
/// Re w', Im w'.
pub type Weights<'w> = [&'w mut [f64]; 4];

/// The sums at one point: Σ_j w_j c_pj and Σ_j w'_j c_pj for every p.
pub struct PointSums {
    pub first: Vec<c64>,
    pub second: Vec<c64>,
}

impl PoleSums {
    /// Sums × weights coefficients.
    pub fn new(coefficients: Mat<f64>) -> PoleSums {
        PoleSums { coefficients }
    }

    /// The sums at each point, with `weights(z, rows)` writing point z's four
    /// weight rows; in the points' order.
    pub fn at(&self, points: &[c64], weights: impl Fn(c64, Weights<'_>) + Sync) -> Vec<PointSums> {
        let (sums, columns) = (self.coefficients.nrows(), self.coefficients.ncols());
        points
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut rows = vec![0.0; 4 * columns * chunk.len()];
                for (point, &z) in rows.chunks_exact_mut(4 * columns).zip(chunk) {
                    let (first, rest) = point.split_at_mut(columns);
                    let (first_im, rest) = rest.split_at_mut(columns);
                    let (second, second_im) = rest.split_at_mut(columns);
                    weights(z, [first, first_im, second, second_im]);
                }
                let mut out = Mat::<f64>::zeros(sums, 4 * chunk.len());
                let rows = MatRef::from_column_major_slice(&rows, columns, 4 * chunk.len());
                matmul(out.as_mut(), Accum::Replace, self.coefficients.as_ref(), rows, 1.0, Par::Seq);
                let sum = |column: usize| (0..sums).map(|p| c64::new(out[(p, column)], out[(p, column + 1)])).collect();
                (0..chunk.len()).map(|i| PointSums { first: sum(4 * i), second: sum(4 * i + 2) }).collect::<Vec<_>>()
            })
            .collect()
    }
}

/// Writes t_j = 1/(z − p_j) and t_j² for poles p_j given by their real and
/// imaginary parts, into `t` (Re, Im) and `t2` (Re, Im): a loop over plain
/// slices that the compiler vectorises.
pub fn reciprocals(z: c64, re: &[f64], im: &[f64], [t_re, t_im, t2_re, t2_im]: Weights<'_>) {
    let n = re.len();
    let (im, t_re, t_im, t2_re, t2_im) = (&im[..n], &mut t_re[..n], &mut t_im[..n], &mut t2_re[..n], &mut t2_im[..n]);
    for j in 0..n {
        let (dr, di) = (z.re - re[j], z.im - im[j]);
        let inverse = 1.0 / (dr * dr + di * di);
        let (tr, ti) = (dr * inverse, -di * inverse);
        t_re[j] = tr;
        t_im[j] = ti;
        t2_re[j] = tr * tr - ti * ti;
        t2_im[j] = 2.0 * tr * ti;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched sums against the sums written out point by point and
    /// pole by pole in complex arithmetic (independent: no matrix product),
    /// over more points than one chunk.
    #[test]
    fn batched_pole_sums_equal_the_direct_sums() {
        let poles: Vec<c64> = (0..37).map(|j| c64::new(-0.3 * j as f64, 10.0 + 7.0 * j as f64)).collect();
        let coefficients = Mat::from_fn(3, poles.len(), |p, j| ((p + 1) * (j + 2)) as f64 % 7.0 - 3.0);
        let sums = PoleSums::new(coefficients.clone());
        let points: Vec<c64> = (0..21).map(|i| c64::new(1.0 + i as f64, 3.5 * i as f64 - 20.0)).collect();
        let (re, im): (Vec<f64>, Vec<f64>) = poles.iter().map(|p| (p.re, p.im)).unzip();
        let batched = sums.at(&points, |z, rows| reciprocals(z, &re, &im, rows));
        assert_eq!(batched.len(), points.len());
        for (z, got) in points.iter().zip(&batched) {
            for p in 0..3 {
                let t = |j: usize| c64::new(1.0, 0.0) / (z - poles[j]);
                let first: c64 = (0..poles.len()).map(|j| t(j) * coefficients[(p, j)]).sum();
                let second: c64 = (0..poles.len()).map(|j| t(j) * t(j) * coefficients[(p, j)]).sum();
                assert!((got.first[p] - first).norm() <= 1e-13 * first.norm().max(1.0), "{z} {p}");
                assert!((got.second[p] - second).norm() <= 1e-13 * second.norm().max(1e-3), "{z} {p}");
            }
        }
    }
}
