//! Symmetric positive-definite band matrices and their Cholesky factorisation, for one
//! filament's 3n×3n block (bending couples a vertex with its second neighbours, so with
//! coordinates interleaved the half-bandwidth is 8). Factorisation costs O(n·w²), a solve
//! O(n·w).

/// A symmetric band matrix holding its lower band row by row: entry (i, j), i − w ≤ j ≤ i, at
/// `data[i·(w+1) + (i − j)]`.
#[derive(Debug, Default)]
pub struct BandedSpd {
    dim: usize,
    half_bandwidth: usize,
    data: Vec<f64>,
}

impl Clone for BandedSpd {
    fn clone(&self) -> Self {
        BandedSpd {
            dim: self.dim,
            half_bandwidth: self.half_bandwidth,
            data: self.data.clone(),
        }
    }

    /// Copies into the existing storage (no allocation once it is large enough): the step
    /// copies every filament's matrix into its factor this way.
    fn clone_from(&mut self, source: &Self) {
        self.dim = source.dim;
        self.half_bandwidth = source.half_bandwidth;
        self.data.clone_from(&source.data);
    }
}

/// The matrix was not positive definite (pivot `index` was `pivot` ≤ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    pub index: usize,
    pub pivot: f64,
}

/// The half-bandwidth of filament blocks, with its own solve kernel.
const FAST_BANDWIDTH: usize = 8;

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
        self.forward(b, 0);
        self.backward(b);
    }

    /// Forward sweep y = L⁻¹·b in place, for a `b` that is zero before row `start` (those rows
    /// stay zero and are skipped).
    pub fn forward(&self, b: &mut [f64], start: usize) {
        let w = self.half_bandwidth;
        if w == FAST_BANDWIDTH {
            return self.forward_w8(b, start);
        }
        let stride = w + 1;
        let n = self.dim;
        let b = &mut b[..n];
        // row i · (y_{i−1}, y_{i−2}, …)
        for (i, row) in self.data.chunks_exact(stride).enumerate().skip(start) {
            let reach = w.min(i);
            let mut s = b[i];
            for (d, &l) in row[1..=reach].iter().enumerate() {
                s -= l * b[i - 1 - d];
            }
            b[i] = s * row[0];
        }
    }

    /// Backward sweep x = L⁻ᵀ·y in place.
    pub fn backward(&self, b: &mut [f64]) {
        let w = self.half_bandwidth;
        if w == FAST_BANDWIDTH {
            return self.backward_w8(b);
        }
        let stride = w + 1;
        let n = self.dim;
        let b = &mut b[..n];
        // once x_i is known, remove it from the rows above
        for (i, row) in self.data.chunks_exact(stride).enumerate().rev() {
            let xi = b[i] * row[0];
            b[i] = xi;
            let reach = w.min(i);
            for (d, &l) in row[1..=reach].iter().enumerate() {
                b[i - 1 - d] -= l * xi;
            }
        }
    }

    /// [`BandedSpd::forward`] for half-bandwidth 8. Past the first rows the sweep keeps its
    /// last eight unknowns in registers, sums the seven far terms of a row in two chains and
    /// subtracts the nearest term last, so the dependency from one row to the next is one
    /// multiply–subtract (the generic sweep waits on eight). The results differ from the
    /// generic sweep by rounding only.
    fn forward_w8(&self, b: &mut [f64], start: usize) {
        const S: usize = 9;
        let n = self.dim;
        let b = &mut b[..n];
        let data = &self.data[..n * S];
        let head = (start + 8).min(n);
        for i in start..head {
            let row = &data[i * S..(i + 1) * S];
            let mut s = b[i];
            for d in 0..i.min(8) {
                s -= row[1 + d] * b[i - 1 - d];
            }
            b[i] = s * row[0];
        }
        if n > head {
            // w_d = y_{i−1−d}
            let h = head;
            let (mut w0, mut w1, mut w2, mut w3) = (b[h - 1], b[h - 2], b[h - 3], b[h - 4]);
            let (mut w4, mut w5, mut w6, mut w7) = (b[h - 5], b[h - 6], b[h - 7], b[h - 8]);
            for (bi, row) in b[h..].iter_mut().zip(data[h * S..].chunks_exact(S)) {
                let l: &[f64; S] = row.try_into().unwrap();
                let odd = l[2] * w1 + l[4] * w3 + l[6] * w5 + l[8] * w7;
                let even = l[3] * w2 + l[5] * w4 + l[7] * w6;
                let y = ((*bi - (odd + even)) - l[1] * w0) * l[0];
                *bi = y;
                (w7, w6, w5, w4, w3, w2, w1, w0) = (w6, w5, w4, w3, w2, w1, w0, y);
            }
        }
    }

    /// [`BandedSpd::backward`] for half-bandwidth 8, by columns:
    /// x_i = (y_i − Σ_d L[i+1+d][i]·x_{i+1+d})/L_ii, with the same register scheme.
    fn backward_w8(&self, b: &mut [f64]) {
        const S: usize = 9;
        let n = self.dim;
        let b = &mut b[..n];
        let data = &self.data[..n * S];
        let tail = n.saturating_sub(8);
        for i in (tail..n).rev() {
            let mut s = b[i];
            for d in (0..n - 1 - i).rev() {
                s -= data[(i + 1 + d) * S + 1 + d] * b[i + 1 + d];
            }
            b[i] = s * data[i * S];
        }
        if tail > 0 {
            // w_d = x_{i+1+d}
            let (mut w0, mut w1, mut w2, mut w3) = (b[tail], b[tail + 1], b[tail + 2], b[tail + 3]);
            let (mut w4, mut w5, mut w6, mut w7) =
                (b[tail + 4], b[tail + 5], b[tail + 6], b[tail + 7]);
            for i in (0..tail).rev() {
                let below: &[f64; 8 * S] = data[(i + 1) * S..(i + 9) * S].try_into().unwrap();
                let odd = below[S + 2] * w1
                    + below[3 * S + 4] * w3
                    + below[5 * S + 6] * w5
                    + below[7 * S + 8] * w7;
                let even = below[2 * S + 3] * w2 + below[4 * S + 5] * w4 + below[6 * S + 7] * w6;
                let x = ((b[i] - (odd + even)) - below[1] * w0) * data[i * S];
                b[i] = x;
                (w7, w6, w5, w4, w3, w2, w1, w0) = (w6, w5, w4, w3, w2, w1, w0, x);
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

    /// The kernels of the filament bandwidth agree with a dense reference at every size
    /// (shorter than the band, around it, longer).
    #[test]
    fn filament_bandwidth_kernels_match_dense() {
        for n in [1, 3, 8, 9, 16, 17, 33] {
            let w = FAST_BANDWIDTH;
            let mut a = BandedSpd::default();
            a.reset(n, w);
            let mut dense = vec![vec![0.0; n]; n];
            for i in 0..n {
                a.add(i, i, 20.0 + (i % 5) as f64);
                dense[i][i] += 20.0 + (i % 5) as f64;
                for d in 1..=w.min(i) {
                    let v = ((i * 7 + d * 3) % 11) as f64 / 11.0 - 0.5;
                    a.add(i, i - d, v);
                    dense[i][i - d] += v;
                    dense[i - d][i] += v;
                }
            }
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
            let mut y = vec![0.0; n];
            a.mul(&x, &mut y);
            for i in 0..n {
                let want: f64 = (0..n).map(|j| dense[i][j] * x[j]).sum();
                assert!((y[i] - want).abs() < 1e-12, "mul n={n} row {i}");
            }
            let mut f = a.clone();
            f.factorize().unwrap();
            f.solve_factored(&mut y);
            for i in 0..n {
                assert!((y[i] - x[i]).abs() < 1e-12, "solve n={n} row {i}");
            }
        }
    }

    /// A forward sweep that skips the leading zero rows of its right-hand side gives the
    /// full sweep's result, in both kernels.
    #[test]
    fn forward_from_a_later_row_matches_the_full_sweep() {
        for (n, w) in [(33, FAST_BANDWIDTH), (20, 3)] {
            let mut a = BandedSpd::default();
            a.reset(n, w);
            for i in 0..n {
                a.add(i, i, 12.0 + (i % 4) as f64);
                for d in 1..=w.min(i) {
                    a.add(i, i - d, ((i + 2 * d) % 7) as f64 / 7.0 - 0.4);
                }
            }
            a.factorize().unwrap();
            for start in [0, 1, 5, 9, 12, n - 1] {
                let b: Vec<f64> = (0..n)
                    .map(|i| {
                        if i < start {
                            0.0
                        } else {
                            (i as f64 * 0.9).sin()
                        }
                    })
                    .collect();
                let (mut full, mut skip) = (b.clone(), b);
                a.forward(&mut full, 0);
                a.forward(&mut skip, start);
                for i in 0..n {
                    assert!(
                        (full[i] - skip[i]).abs() < 1e-14,
                        "n={n} start={start} row {i}"
                    );
                }
            }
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
