//! Test pencils with independently known spectra (closed forms), plus a realistic-size lattice for
//! timing.

use faer::sparse::{SparseColMat, Triplet};
use std::f64::consts::PI;

use super::lanczos::Random;

/// How a spring–mass chain is held.
#[derive(Clone, Copy)]
pub enum ChainEnds {
    /// Both ends attached to the ground by a spring: no zero mode.
    Fixed,
    /// Both ends free: one rigid-body (zero) mode.
    Free,
}

/// A pencil with its closed-form eigenvalues, ascending.
pub struct Problem {
    pub k: SparseColMat<usize, f64>,
    pub m: SparseColMat<usize, f64>,
    pub eigenvalues: Vec<f64>,
}

impl Problem {
    pub fn eigenvalue(&self, j: usize) -> f64 {
        self.eigenvalues[j]
    }

    /// The least count ≥ `count` that ends on a whole multiplet (does not split a multiple eigenvalue).
    pub fn whole_multiplets(&self, count: usize) -> usize {
        (count..self.eigenvalues.len()).find(|&c| self.eigenvalues[c - 1] < self.eigenvalues[c]).unwrap()
    }

    /// A cutoff halfway between closed-form eigenvalues `count - 1` and `count`, so that exactly
    /// `count` modes (counted with multiplicity) lie below it.
    pub fn cutoff_keeping(&self, count: usize) -> f64 {
        let above = self.eigenvalues[count];
        let below = self.eigenvalues[..count].iter().rev().find(|&&v| v < above).copied().unwrap();
        assert!(self.eigenvalues[count - 1] < above, "cutoff would split a multiple eigenvalue");
        0.5 * (below + above)
    }
}

const SPRING: f64 = 2.5e6;
const MASS: f64 = 1.5;

fn sparse(n: usize, triplets: &[Triplet<usize, usize, f64>]) -> SparseColMat<usize, f64> {
    SparseColMat::try_new_from_triplets(n, n, triplets).unwrap()
}

/// n equal masses joined by equal springs, lumped masses. Closed forms: fixed–fixed
/// ω_j² = 4 k/m sin²(jπ/(2(n+1))), j = 1…n; free–free ω_j² = 4 k/m sin²(jπ/(2n)), j = 0…n−1.
pub fn chain(n: usize, ends: ChainEnds) -> Problem {
    let mut k = Vec::new();
    for i in 0..n {
        let grounded = matches!(ends, ChainEnds::Fixed) && (i == 0 || i == n - 1);
        let neighbours = usize::from(i > 0) + usize::from(i + 1 < n);
        let diagonal = neighbours as f64 + if grounded { 1.0 } else { 0.0 };
        k.push(Triplet::new(i, i, diagonal * SPRING));
        if i + 1 < n {
            k.push(Triplet::new(i, i + 1, -SPRING));
            k.push(Triplet::new(i + 1, i, -SPRING));
        }
    }
    let m: Vec<_> = (0..n).map(|i| Triplet::new(i, i, MASS)).collect();
    let eigenvalues = match ends {
        ChainEnds::Fixed => {
            (1..=n).map(|j| 4.0 * SPRING / MASS * (j as f64 * PI / (2.0 * (n + 1) as f64)).sin().powi(2)).collect()
        }
        ChainEnds::Free => {
            (0..n).map(|j| 4.0 * SPRING / MASS * (j as f64 * PI / (2.0 * n as f64)).sin().powi(2)).collect()
        }
    };
    Problem { k: sparse(n, &k), m: sparse(n, &m), eigenvalues }
}

/// 1D linear finite elements of a fixed–fixed string with `n` interior nodes: stiffness
/// tridiag(−1, 2, −1)·s/h and consistent mass tridiag(1, 4, 1)·ρh/6, as dense tridiagonal rows,
/// with closed-form generalized eigenvalues (6 s/(ρh²)) (1 − cos θ_j)/(2 + cos θ_j), θ_j = jπ/(n+1).
struct Linear1d {
    stiffness: [f64; 2],
    mass: [f64; 2],
    eigenvalues: Vec<f64>,
}

fn linear_1d(n: usize, h: f64) -> Linear1d {
    let (s, rho) = (SPRING, MASS);
    let eigenvalues = (1..=n)
        .map(|j| {
            let c = (j as f64 * PI / (n + 1) as f64).cos();
            6.0 * s / (rho * h * h) * (1.0 - c) / (2.0 + c)
        })
        .collect();
    Linear1d { stiffness: [2.0 * s / h, -s / h], mass: [4.0 * rho * h / 6.0, rho * h / 6.0], eigenvalues }
}

impl Linear1d {
    /// Entry (i, j) of the tridiagonal matrix with diagonal `d[0]` and off-diagonal `d[1]`.
    fn entry(d: [f64; 2], i: usize, j: usize) -> f64 {
        match i.abs_diff(j) {
            0 => d[0],
            1 => d[1],
            _ => 0.0,
        }
    }
}

/// A membrane (`dims.len()` = 2) or block (3) of multilinear finite elements, fixed on its boundary,
/// `nodes` interior nodes a side. K = Σ_axes K₁ ⊗ M₁ ⊗ …, M = M₁ ⊗ M₁ ⊗ …, so the eigenvalues are
/// the sums of one closed-form 1D eigenvalue per axis (see [`linear_1d`]) — with many exact
/// multiplicities from the symmetric axes.
pub fn tensor_grid(nodes: usize, dims: usize) -> Problem {
    let one = linear_1d(nodes, 1.0 / (nodes + 1) as f64);
    let n = nodes.pow(dims as u32);
    let digits = |mut index: usize| {
        let mut d = [0usize; 3];
        for slot in d.iter_mut().take(dims) {
            *slot = index % nodes;
            index /= nodes;
        }
        d
    };
    let (mut k, mut m) = (Vec::new(), Vec::new());
    for row in 0..n {
        let a = digits(row);
        // Neighbours differ by at most one in every axis.
        for offset in 0..3usize.pow(dims as u32) {
            let mut b = [0usize; 3];
            let mut inside = true;
            let mut o = offset;
            for axis in 0..dims {
                let shifted = a[axis] as isize + (o % 3) as isize - 1;
                o /= 3;
                inside &= shifted >= 0 && shifted < nodes as isize;
                b[axis] = shifted.max(0) as usize;
            }
            if !inside {
                continue;
            }
            let col = (0..dims).rev().fold(0, |acc, axis| acc * nodes + b[axis]);
            let mass_factor = |axis: usize| Linear1d::entry(one.mass, a[axis], b[axis]);
            let mass: f64 = (0..dims).map(mass_factor).product();
            let stiffness: f64 = (0..dims)
                .map(|axis| {
                    (0..dims)
                        .map(|other| {
                            if other == axis {
                                Linear1d::entry(one.stiffness, a[other], b[other])
                            } else {
                                mass_factor(other)
                            }
                        })
                        .product::<f64>()
                })
                .sum();
            k.push(Triplet::new(row, col, stiffness));
            m.push(Triplet::new(row, col, mass));
        }
    }
    // Summed in sorted order, so that permuted index triples give bitwise-equal multiple values.
    let mut eigenvalues: Vec<f64> = (0..n)
        .map(|index| {
            let mut d = digits(index);
            d[..dims].sort_unstable();
            d[..dims].iter().map(|&i| one.eigenvalues[i]).sum()
        })
        .collect();
    eigenvalues.sort_by(f64::total_cmp);
    Problem { k: sparse(n, &k), m: sparse(n, &m), eigenvalues }
}

/// A random sparse pencil: K and M symmetric with a few random off-diagonal entries per column and
/// strictly dominant positive diagonals (so K is positive definite and M positive definite and not
/// diagonal). Its eigenvalues are not known in closed form: compare with the dense solver.
pub fn random_pencil(n: usize, seed: u64) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let mut rng = Random::new(seed);
    let mut build = |scale: f64, per_column: usize, dominance: f64| {
        let mut triplets = Vec::new();
        let mut row_sum = vec![0.0; n];
        for j in 0..n {
            for _ in 0..per_column {
                let i = (rng.uniform() * n as f64) as usize % n;
                if i == j {
                    continue;
                }
                let v = scale * (rng.uniform() - 0.5);
                triplets.push(Triplet::new(i, j, v));
                triplets.push(Triplet::new(j, i, v));
                row_sum[i] += v.abs();
                row_sum[j] += v.abs();
            }
        }
        for (i, s) in row_sum.iter().enumerate() {
            triplets.push(Triplet::new(i, i, dominance * s + scale * (0.1 + rng.uniform())));
        }
        sparse(n, &triplets)
    };
    let k = build(1.0e6, 3, 1.05);
    let m = build(1.0, 2, 2.0);
    (k, m)
}

/// A realistic-size stiffness for timing: a box lattice of `nx × ny × nz` nodes (3 DOFs each,
/// spacing `h`) joined by axial steel-like springs to all 26 neighbours (the pattern of a hex8
/// mesh), a consistent trilinear-like mass (ρh³ per cell spread by the 1D weights [2 1; 1 2]/6 per
/// axis), and ground springs under the bottom edge line every fifth node, like a rail on sleepers.
pub fn spring_lattice(nx: usize, ny: usize, nz: usize, h: f64) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let node = |x: usize, y: usize, z: usize| (z * ny + y) * nx + x;
    let n = 3 * nx * ny * nz;
    let (young, density) = (2.1e11, 7800.0);
    let (mut k, mut m) = (Vec::new(), Vec::new());
    let add_spring = |k: &mut Vec<Triplet<usize, usize, f64>>, a: usize, b: usize, dir: [f64; 3], stiffness: f64| {
        let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let e = dir.map(|c| c / len);
        for p in 0..3 {
            for q in 0..3 {
                let v = stiffness * e[p] * e[q];
                k.push(Triplet::new(3 * a + p, 3 * a + q, v));
                k.push(Triplet::new(3 * b + p, 3 * b + q, v));
                k.push(Triplet::new(3 * a + p, 3 * b + q, -v));
                k.push(Triplet::new(3 * b + p, 3 * a + q, -v));
            }
        }
    };
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let a = node(x, y, z);
                for (dx, dy, dz) in (0..27).map(|o| (o % 3, (o / 3) % 3, o / 9)) {
                    let (bx, by, bz) = (x + dx, y + dy, z + dz);
                    // Each pair once: the neighbour must come later in (z, y, x) lexicographic order.
                    if (dx, dy, dz) == (1, 1, 1) || bx < 1 || by < 1 || bz < 1 || bx > nx || by > ny || bz > nz {
                        continue;
                    }
                    let (bx, by, bz) = (bx - 1, by - 1, bz - 1);
                    let offset = [bx as f64 - x as f64, by as f64 - y as f64, bz as f64 - z as f64];
                    if (bz, by, bx) <= (z, y, x) {
                        continue;
                    }
                    let len = (offset.iter().map(|c| c * c).sum::<f64>()).sqrt();
                    add_spring(&mut k, a, node(bx, by, bz), offset, young * h / len);
                }
            }
        }
    }
    // Consistent mass, cell by cell.
    let weight = |same: bool| if same { 2.0 / 6.0 } else { 1.0 / 6.0 };
    let cell_mass = density * h * h * h;
    for z in 0..nz - 1 {
        for y in 0..ny - 1 {
            for x in 0..nx - 1 {
                let corners: Vec<[usize; 3]> =
                    (0..8).map(|c| [x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2)]).collect();
                for a in &corners {
                    for b in &corners {
                        let w: f64 = (0..3).map(|axis| weight(a[axis] == b[axis])).product();
                        for p in 0..3 {
                            m.push(Triplet::new(
                                3 * node(a[0], a[1], a[2]) + p,
                                3 * node(b[0], b[1], b[2]) + p,
                                cell_mass * w,
                            ));
                        }
                    }
                }
            }
        }
    }
    for x in (0..nx).step_by(5) {
        let a = node(x, ny / 2, 0);
        for p in 0..3 {
            k.push(Triplet::new(3 * a + p, 3 * a + p, 5e8));
        }
    }
    (sparse(n, &k), sparse(n, &m))
}
