//! `layers.csv` (with `output.layers = true`): per sample and per segment, its height (the z
//! of its midpoint, µm), the birth time of its filament (s) and the local density (µm⁻²): the
//! polymer length inside the slice of height δz = `output.slice_height` centred on the
//! segment's midpoint, divided by the slice volume S·δz (supplement Figs. S10, S11).
//!
//! The slice is not cut at the bottom (z = 0) or the lid: near them it reaches outside the
//! network and the density reads lower. Every slice then has the same volume, and the local
//! density integrated over the slice centre gives back the total: S·∫ρ(z)dz = total polymer
//! length, exactly. The birth time is the filament's (its creation time): a segment has no
//! creation time of its own, since growth resamples the chain at equal spacing.

use super::timeseries::Appender;
use crate::error::RunError;
use crate::model::World;
use std::io::Write;
use std::path::Path;

/// Segments whose ends differ in height by at most this (µm) count as horizontal (a step in
/// L(<z)); a steeper slope would only amplify rounding.
pub const FLAT: f64 = 1e-9;

/// Polymer length below a height, L(<z), for a set of straight segments: a piecewise-linear
/// non-decreasing function of z, evaluated in O(log n).
#[derive(Debug, Clone)]
pub struct LengthProfile {
    /// Breakpoints (µm), increasing.
    z: Vec<f64>,
    /// L at each breakpoint, jumps of horizontal segments included (µm).
    at: Vec<f64>,
    /// dL/dz just above each breakpoint (µm/µm).
    slope: Vec<f64>,
}

impl LengthProfile {
    /// Builds the profile of segments given as (z of one end, z of the other, length).
    /// A horizontal segment (|Δz| below [`FLAT`]) counts wholly at its height.
    pub fn new(segments: &[(f64, f64, f64)]) -> LengthProfile {
        // events: (z, change of slope, jump, change of the number of sloped segments open)
        let mut ev: Vec<(f64, f64, f64, i64)> = Vec::with_capacity(2 * segments.len());
        for &(a, b, len) in segments {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            if hi - lo > FLAT {
                let k = len / (hi - lo);
                ev.push((lo, k, 0.0, 1));
                ev.push((hi, -k, 0.0, -1));
            } else {
                ev.push((0.5 * (lo + hi), 0.0, len, 0));
            }
        }
        ev.sort_by(|p, q| p.0.total_cmp(&q.0));
        let (mut z, mut at, mut slope) = (Vec::new(), Vec::new(), Vec::new());
        let (mut l, mut k, mut open) = (0.0, 0.0, 0i64);
        for (zi, dk, jump, dopen) in ev {
            if let Some(&last) = z.last() {
                if zi > last {
                    l += k * (zi - last);
                    z.push(zi);
                    at.push(l);
                    slope.push(k);
                }
            } else {
                z.push(zi);
                at.push(l);
                slope.push(k);
            }
            l += jump;
            k += dk;
            open += dopen;
            if open == 0 {
                // no sloped segment spans this gap: drop the rounding left by ±k
                k = 0.0;
            }
            let i = at.len() - 1;
            at[i] = l;
            slope[i] = k;
        }
        LengthProfile { z, at, slope }
    }

    /// L(≤ t): polymer length at heights up to `t` (µm).
    pub fn below(&self, t: f64) -> f64 {
        let i = self.z.partition_point(|&z| z <= t);
        if i == 0 {
            return 0.0;
        }
        self.at[i - 1] + self.slope[i - 1] * (t - self.z[i - 1])
    }

    /// Polymer length in the slice (c − δz/2, c + δz/2] (µm).
    pub fn in_slice(&self, c: f64, dz: f64) -> f64 {
        self.below(c + dz / 2.0) - self.below(c - dz / 2.0)
    }

    /// The breakpoints (µm): where the slope of L changes.
    pub fn breakpoints(&self) -> &[f64] {
        &self.z
    }
}

/// The segments of `world` as (z start, z end, length) in filament order; the length of each
/// is its filament's segment length L/(n − 1).
pub fn segments(world: &World) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(world.positions.len());
    for f in &world.filaments {
        let b = f.segment_length();
        let p = &world.positions[f.range()];
        out.extend(p.windows(2).map(|w| (w[0].z, w[1].z, b)));
    }
    out
}

/// Appends every segment at every sample to `layers.csv`.
pub struct LayersWriter {
    file: Appender,
    /// Piston area S (µm²).
    area: f64,
    /// δz (µm).
    slice_height: f64,
}

impl LayersWriter {
    /// Creates the file and writes the header
    /// `time,filament,segment,height,birth_time,local_density`.
    pub fn create(dir: &Path, area: f64, slice_height: f64) -> Result<Self, RunError> {
        let file = Appender::create(
            dir.join("layers.csv"),
            "time,filament,segment,height,birth_time,local_density",
        )?;
        Ok(LayersWriter {
            file,
            area,
            slice_height,
        })
    }

    /// Continues an existing file after its first `len` bytes (a resumed run).
    pub fn reopen(dir: &Path, len: u64, area: f64, slice_height: f64) -> Result<Self, RunError> {
        let file = Appender::reopen(dir.join("layers.csv"), len)?;
        Ok(LayersWriter {
            file,
            area,
            slice_height,
        })
    }

    /// Bytes written so far, synced to disk (what a checkpoint records).
    pub fn durable_len(&mut self) -> Result<u64, RunError> {
        self.file.durable_len()
    }

    /// Writes every segment of `world` at time `time`; segment 0 is at the minus end.
    pub fn write(&mut self, time: f64, world: &World) -> Result<(), RunError> {
        let profile = LengthProfile::new(&segments(world));
        let volume = self.area * self.slice_height;
        for f in &world.filaments {
            let p = &world.positions[f.range()];
            for (k, w) in p.windows(2).enumerate() {
                let z = 0.5 * (w[0].z + w[1].z);
                let rho = profile.in_slice(z, self.slice_height) / volume;
                let a = &mut self.file;
                writeln!(a.out, "{time},{},{k},{z},{},{rho}", f.id, f.birth_time)
                    .map_err(|e| RunError::output(&a.path, e))?;
            }
        }
        Ok(())
    }

    /// Flushes to disk, reporting any write error.
    pub fn finish(self) -> Result<(), RunError> {
        self.file.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, uniform, Purpose};

    fn random_segments(n: usize) -> Vec<(f64, f64, f64)> {
        let mut r = stream(3, Purpose::Placement, 0);
        (0..n)
            .map(|i| {
                let a = 2.0 * uniform(&mut r);
                // every 7th segment horizontal
                let b = if i % 7 == 0 {
                    a
                } else {
                    a + 0.06 * (uniform(&mut r) - 0.5)
                };
                (a, b, 0.03 + 0.01 * uniform(&mut r))
            })
            .collect()
    }

    /// Brute force: the overlap of each segment with the slice, by its share of |Δz|.
    fn brute(segs: &[(f64, f64, f64)], c: f64, dz: f64) -> f64 {
        let (w0, w1) = (c - dz / 2.0, c + dz / 2.0);
        segs.iter()
            .map(|&(a, b, len)| {
                let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
                if hi > lo {
                    len * ((hi.min(w1) - lo.max(w0)).max(0.0)) / (hi - lo)
                } else if lo > w0 && lo <= w1 {
                    len
                } else {
                    0.0
                }
            })
            .sum()
    }

    #[test]
    fn slice_lengths_match_the_brute_force_overlap() {
        let segs = random_segments(500);
        let p = LengthProfile::new(&segs);
        for i in 0..200 {
            let c = -0.2 + 2.4 * i as f64 / 199.0;
            let (fast, slow) = (p.in_slice(c, 0.2), brute(&segs, c, 0.2));
            assert!((fast - slow).abs() < 1e-11, "at {c}: {fast} vs {slow}");
        }
    }

    #[test]
    fn slice_density_integrates_to_the_total_polymer_length() {
        // ∫ L(c − δ/2 < z ≤ c + δ/2) dc = δ·L_total; the integrand is piecewise linear with
        // breaks at the profile's breakpoints ± δ/2, so the trapezoid rule on them is exact
        let segs = random_segments(300);
        let total: f64 = segs.iter().map(|s| s.2).sum();
        let p = LengthProfile::new(&segs);
        let dz = 0.2;
        let mut knots: Vec<f64> = p
            .breakpoints()
            .iter()
            .flat_map(|&z| [z - dz / 2.0, z + dz / 2.0])
            .collect();
        knots.sort_by(f64::total_cmp);
        let f = |c: f64| p.in_slice(c, dz);
        let integral: f64 = knots
            .windows(2)
            .map(|w| {
                // a horizontal segment makes a step, not a kink: evaluate just inside
                // (for a linear piece f(a + ε) + f(b − ε) = f(a) + f(b): no error from ε)
                let eps = 1e-6 * (w[1] - w[0]);
                0.5 * (f(w[0] + eps) + f(w[1] - eps)) * (w[1] - w[0])
            })
            .sum();
        assert!(
            (integral / dz - total).abs() < 1e-9 * total,
            "{} vs {total}",
            integral / dz
        );
    }
}
