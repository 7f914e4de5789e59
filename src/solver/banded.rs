//! Symmetric positive-definite band matrices and their Cholesky factorisation, for one
//! filament's 3n×3n block (bending couples a vertex with its second neighbours, so with
//! coordinates interleaved the half-bandwidth is 8). Factorisation costs O(n·w²), a solve
//! O(n·w).

/// A symmetric band matrix holding its lower band row by row: entry (i, j), i − w ≤ j ≤ i, at
/// `data[i·(w+1) + (i − j)]`.
#[derive(Debug, Clone, Default)]
pub struct BandedSpd {
    dim: usize,
    half_bandwidth: usize,
    data: Vec<f64>,
}

/// The matrix was not positive definite (pivot `index` was `pivot` ≤ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    pub index: usize,
    pub pivot: f64,
}

impl BandedSpd {
    /// Resizes to `dim` with half-bandwidth `w` and zeroes every entry (keeps the allocation).
    pub fn reset(&mut self, dim: usize, w: usize) {
        self.dim = dim;
        self.half_bandwidth = w;
        self.data.clear();
        self.data.resize(dim * (w + 1), 0.0);
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(j <= i && i - j <= self.half_bandwidth && i < self.dim);
        i * (self.half_bandwidth + 1) + (i - j)
    }

    /// Adds `v` to entry (i, j) (and so to (j, i)); |i − j| must lie within the band.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (a, b) = if i >= j { (i, j) } else { (j, i) };
        let k = self.idx(a, b);
        self.data[k] += v;
    }

    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (a, b) = if i >= j { (i, j) } else { (j, i) };
        if a - b > self.half_bandwidth {
            0.0
        } else {
            self.data[self.idx(a, b)]
        }
    }

    /// Replaces row and column `i` by those of the identity (a fixed coordinate).
    pub fn pin(&mut self, i: usize) {
        let w = self.half_bandwidth;
        for j in i.saturating_sub(w)..i {
            let k = self.idx(i, j);
            self.data[k] = 0.0;
        }
        for r in i + 1..(i + w + 1).min(self.dim) {
            let k = self.idx(r, i);
            self.data[k] = 0.0;
        }
        let k = self.idx(i, i);
        self.data[k] = 1.0;
    }

    /// y = A·x.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        let w = self.half_bandwidth;
        let stride = w + 1;
        let n = self.dim;
        let (x, y) = (&x[..n], &mut y[..n]);
        y.fill(0.0);
        for (i, row) in self.data.chunks_exact(stride).enumerate() {
            let xi = x[i];
            let mut acc = row[0] * xi;
            let reach = w.min(i);
            // row[d] holds A[i][i − d]
            for (d, &a) in row[1..=reach].iter().enumerate() {
                let j = i - 1 - d;
                acc += a * x[j];
                y[j] += a * xi;
            }
            y[i] += acc;
        }
    }

    /// Overwrites `self` by its Cholesky factor L (A = L·Lᵀ), lower band, with the diagonal
    /// stored inverted (1/L_ii) so that neither the factorisation nor the solves divide.
    pub fn factorize(&mut self) -> Result<(), NotPositiveDefinite> {
        let w = self.half_bandwidth;
        let stride = w + 1;
        for i in 0..self.dim {
            let j0 = i.saturating_sub(w);
            let (done, rest) = self.data.split_at_mut(i * stride);
            let row_i = &mut rest[..stride];
            // L[i][k] = row_i[i − k] and L[j][k] = row_j[j − k]; every sum runs over k = j0..j
            for j in j0..i {
                let row_j = &done[j * stride..(j + 1) * stride];
                let mut s = row_i[i - j];
                let l_ik = row_i[i - j + 1..=i - j0].iter().rev();
                for (a, b) in l_ik.zip(row_j[1..=j - j0].iter().rev()) {
                    s -= a * b;
                }
                row_i[i - j] = s * row_j[0];
            }
            let mut s = row_i[0];
            for a in row_i[1..=i - j0].iter().rev() {
                s -= a * a;
            }
            if !(s > 0.0) {
                return Err(NotPositiveDefinite { index: i, pivot: s });
            }
            row_i[0] = 1.0 / s.sqrt();
        }
        Ok(())
    }

    /// Solves L·Lᵀ·x = b in place, `self` being a factor from [`BandedSpd::factorize`]. Both
    /// sweeps read the factor row by row.
    pub fn solve_factored(&self, b: &mut [f64]) {
        let w = self.half_bandwidth;
        let stride = w + 1;
        let n = self.dim;
        let b = &mut b[..n];
        // forward: L·y = b, row i · (y_{i−1}, y_{i−2}, …)
        for (i, row) in self.data.chunks_exact(stride).enumerate() {
            let reach = w.min(i);
            let mut s = b[i];
            for (d, &l) in row[1..=reach].iter().enumerate() {
                s -= l * b[i - 1 - d];
            }
            b[i] = s * row[0];
        }
        // backward: Lᵀ·x = y; once x_i is known, remove it from the rows above
        for (i, row) in self.data.chunks_exact(stride).enumerate().rev() {
            let xi = b[i] * row[0];
            b[i] = xi;
            let reach = w.min(i);
            for (d, &l) in row[1..=reach].iter().enumerate() {
                b[i - 1 - d] -= l * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_random_spd_band() {
        let n = 30;
        let w = 4;
        let mut a = BandedSpd::default();
        a.reset(n, w);
        // diagonally dominant symmetric band
        for i in 0..n {
            a.add(i, i, 10.0 + i as f64 * 0.1);
            for d in 1..=w.min(i) {
                a.add(i, i - d, 1.0 / (1.0 + d as f64 + (i % 3) as f64));
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul(&x, &mut b);
        let mut f = a.clone();
        f.factorize().unwrap();
        f.solve_factored(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn rejects_indefinite() {
        let mut a = BandedSpd::default();
        a.reset(2, 1);
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        a.add(1, 0, 2.0);
        assert!(a.factorize().is_err());
    }
}
