//! The discretised breakage system `dN/dt = A N` on a grid.
//!
//! Classes are ascending in size and fragments are never larger than their parent, so A is upper
//! triangular: `A_ik = S_k n_ik` for `i < k` (fragments of class k landing on pivot i, >= 0) and
//! `A_kk = -S_k (1 - n_kk)` (<= 0). Mass conservation is `sum_i x_i n_ik = x_k` for every k.

use super::grid::Grid;
use super::kernels::SelectionRate;
use crate::error::{Error, Result};

/// The upper-triangular breakage matrix, packed by rows: row i holds columns `i..n`
/// contiguously (half the memory of a dense matrix, and the back substitution streams it).
#[derive(Debug, Clone)]
pub struct BreakageMatrix {
    n: usize,
    a: Vec<f64>,
    rates: Vec<f64>,
}

/// Start of row i in the packed storage.
fn row_start(n: usize, i: usize) -> usize {
    i * n - i * i.saturating_sub(1) / 2
}

impl BreakageMatrix {
    /// Assembles `A` from the selection rates and the fragment coefficients `n_ik` filled in by
    /// `fragments(k, column)` (column `i <= k` of the parent k, zero above k). Checks that every
    /// column conserves mass, then sets the diagonal so that it does to round-off.
    pub fn assemble(
        grid: &Grid,
        rate: &dyn SelectionRate,
        mut fragments: impl FnMut(usize, &mut [f64]),
    ) -> Result<Self> {
        let n = grid.len();
        let x = grid.pivots();
        let mut a = vec![0.0; n * (n + 1) / 2];
        let mut rates = vec![0.0; n];
        let mut col = vec![0.0; n];
        for k in 0..n {
            let s = rate.rate(x[k]);
            if !(s.is_finite() && s >= 0.0) {
                return Err(Error::input(format!(
                    "selection rate S({:e}) = {s}: must be finite and >= 0",
                    x[k]
                )));
            }
            rates[k] = s;
            col.iter_mut().for_each(|c| *c = 0.0);
            fragments(k, &mut col);
            let mass: f64 = (0..=k).map(|i| x[i] * col[i]).sum();
            if !(mass.is_finite() && (mass / x[k] - 1.0).abs() < 1e-12)
                || col.iter().any(|c| !(c.is_finite() && *c >= 0.0))
            {
                return Err(Error::Internal(format!(
                    "breakage coefficients of class {k} carry mass {mass:e} for a parent of {:e}",
                    x[k]
                )));
            }
            // The self-class coefficient closes the mass balance of the column exactly (it
            // differs from the computed one by round-off only, checked above).
            let others: f64 = (0..k).map(|i| x[i] * col[i]).sum();
            let nkk = ((x[k] - others) / x[k]).max(0.0);
            for (i, c) in col.iter().enumerate().take(k) {
                a[row_start(n, i) + k - i] = s * c;
            }
            a[row_start(n, k)] = -s * (1.0 - nkk);
        }
        Ok(Self { n, a, rates })
    }

    /// Number of classes.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a matrix of no classes.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Entry `A_ik` (zero below the diagonal).
    pub fn get(&self, i: usize, k: usize) -> f64 {
        if k < i {
            0.0
        } else {
            self.a[row_start(self.n, i) + k - i]
        }
    }

    /// Row `i` from column `i` on (the non-zero part).
    pub fn row_upper(&self, i: usize) -> &[f64] {
        let s = row_start(self.n, i);
        &self.a[s..s + self.n - i]
    }

    /// The selection rates `S_k` at the pivots (1/s).
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// `out = A v`.
    pub fn apply(&self, v: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = dot(self.row_upper(i), &v[i..]);
        }
    }

    /// Solves `(I - tau A) y = b` by back substitution (largest class first); with `tau >= 0` the
    /// inverse is a non-negative matrix, so `b >= 0` gives `y >= 0`.
    pub fn solve_implicit(&self, tau: f64, b: &[f64], y: &mut [f64]) {
        for i in (0..self.n).rev() {
            let row = self.row_upper(i);
            let gain = dot(&row[1..], &y[i + 1..]);
            y[i] = (b[i] + tau * gain) / (1.0 - tau * row[0]);
        }
    }
}

/// Dot product in eight lanes (lets the compiler vectorise; the order is fixed, so results are
/// reproducible).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pbe::kernels::{PowerLawRate, PowerSumBreakage};
    use crate::pbe::Scheme;

    #[test]
    fn columns_conserve_mass_and_signs_hold() {
        let grid = Grid::geometric(1e-6, 10.0, 2f64.powf(0.25)).unwrap();
        let x = grid.pivots();
        let rate = PowerLawRate { k: 2.0, a: 1.5 };
        let kernels = [
            PowerSumBreakage::binary_uniform(),
            PowerSumBreakage::new(vec![(0.4, 0.3), (0.6, 1.2)]).unwrap(),
            PowerSumBreakage::new(vec![(1.0, 1.0)]).unwrap(),
        ];
        for b in &kernels {
            for scheme in [Scheme::FixedPivot, Scheme::CellAverage] {
                let m = scheme.matrix(&grid, &rate, b).unwrap();
                for k in 0..grid.len() {
                    let s = m.rates()[k];
                    let net: f64 = (0..=k).map(|i| x[i] * m.get(i, k)).sum();
                    // The diagonal closes the balance: what is left is round-off of the sum.
                    assert!(net.abs() <= 1e-14 * s * x[k], "{scheme:?} k {k}: {net}");
                    assert!(m.get(k, k) <= 0.0);
                    assert!((0..k).all(|i| m.get(i, k) >= 0.0));
                    assert!((k + 1..grid.len()).all(|i| m.get(i, k) == 0.0));
                }
            }
        }
    }

    #[test]
    fn number_is_kept_except_below_the_first_pivot() {
        // b = 2/y: two fragments per event. Both schemes keep number and mass for every
        // fragment they share between two pivots; only the first cell keeps mass alone.
        let grid = Grid::geometric(1e-3, 1.0, 2f64.powf(0.5)).unwrap();
        let (x, r) = (grid.pivots(), grid.ratio());
        let rate = PowerLawRate { k: 1.0, a: 0.0 };
        let b = PowerSumBreakage::binary_uniform();
        for scheme in [Scheme::FixedPivot, Scheme::CellAverage] {
            let m = scheme.matrix(&grid, &rate, &b).unwrap();
            for k in 2..grid.len() {
                let y = x[k];
                // Fragments per event (S = 1): sum_i n_ik = sum_i A_ik + 1 (the parent lost).
                let frag: f64 = (0..=k).map(|i| m.get(i, k)).sum::<f64>() + 1.0;
                let expected = match scheme {
                    // [0, x0] goes to x0 by mass: x0/y of the 2 x0/y fragments there are lost.
                    Scheme::FixedPivot => 2.0 - x[0] / y,
                    // [0, e0], e0 = x0 (1+r)/2, mean e0/2 < x0: mass e0^2/y kept, number
                    // 2 e0/y replaced by e0^2/(x0 y).
                    Scheme::CellAverage => {
                        let e0 = 0.5 * x[0] * (1.0 + r);
                        2.0 - 2.0 * e0 / y + e0 * e0 / (x[0] * y)
                    }
                };
                // Sums of ~k terms of order 1: round-off 1e-14.
                assert!(
                    (frag - expected).abs() < 1e-13,
                    "{scheme:?} k {k}: {frag} {expected}"
                );
            }
        }
    }

    #[test]
    fn implicit_solve_inverts_and_stays_positive() {
        let grid = Grid::geometric(1e-3, 1.0, 1.5).unwrap();
        let rate = PowerLawRate { k: 1e6, a: 1.0 };
        let m = Scheme::FixedPivot
            .matrix(&grid, &rate, &PowerSumBreakage::binary_uniform())
            .unwrap();
        let n = grid.len();
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let (mut y, mut ay) = (vec![0.0; n], vec![0.0; n]);
        for tau in [1e-9, 1e-3, 1e3] {
            m.solve_implicit(tau, &b, &mut y);
            m.apply(&y, &mut ay);
            for i in 0..n {
                // (I - tau A) y = b to round-off of the largest term.
                let scale = b[i] + tau * ay[i].abs() + y[i];
                assert!((y[i] - tau * ay[i] - b[i]).abs() < 1e-12 * scale);
                assert!(y[i] >= 0.0);
            }
        }
    }
}
