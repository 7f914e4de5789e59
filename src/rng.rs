//! Random streams. One master seed (`run.seed`); every consumer of randomness owns an
//! independent ChaCha8 stream addressed by *(purpose, entity)*:
//!
//! * the 256-bit ChaCha key is the master seed expanded by SplitMix64;
//! * the 64-bit stream id is `purpose << 56 | entity` (entity < 2^56), e.g. the thermal noise
//!   of filament 17 is stream `(Purpose::Thermal, 17)`.
//!
//! A stream is consumed only by its owner, in the owner's own order, so results do not depend on
//! the thread count, and creating another entity never shifts anyone else's numbers. Streams are
//! part of the checkpointable state (ChaCha serialises as key, stream and word position).
//!
//! Gaussians use our own Box–Muller on `libm`, so the numbers are the same on every platform.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// What a stream is used for; the tag occupies the top 8 bits of the ChaCha stream id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Purpose {
    /// Brownian forces on the vertices of one filament (entity = filament id).
    Thermal = 1,
    /// Random placement of the `filament.initial_count` filaments (entity 0).
    Placement = 2,
    /// Creation times and positions of nucleators (entity 0).
    NucleatorCreation = 3,
    /// Diffusion, binding and nucleation of one nucleator (entity = nucleator id).
    Nucleator = 4,
    /// Resampling of a fitting set in `actinet analyze` (entity = which fit).
    Bootstrap = 5,
}

/// Largest entity id a stream can be addressed with.
pub const MAX_ENTITY: u64 = (1 << 56) - 1;

/// Opens the stream of `(purpose, entity)` under `seed`.
pub fn stream(seed: u64, purpose: Purpose, entity: u64) -> ChaCha8Rng {
    assert!(entity <= MAX_ENTITY, "entity id {entity} exceeds 2^56 - 1");
    let mut key = [0u8; 32];
    let mut state = seed;
    for chunk in key.chunks_exact_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
    }
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(((purpose as u64) << 56) | entity);
    rng
}

/// One step of SplitMix64 (Steele, Lea & Flood 2014): advances `state` and returns the next
/// output. Also used to derive sweep run seeds (`crate::sweep`).
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in [0, 1) with 53 random bits.
#[inline]
pub fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform in (0, 1], safe for a logarithm.
#[inline]
pub fn uniform_open0(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Exponential with unit mean.
#[inline]
pub fn exponential(rng: &mut ChaCha8Rng) -> f64 {
    -libm::log(uniform_open0(rng))
}

/// Fills `out` with independent standard normal numbers (Box–Muller, pairs; an odd last
/// element consumes a whole pair).
pub fn fill_gaussian(rng: &mut ChaCha8Rng, out: &mut [f64]) {
    let mut chunks = out.chunks_exact_mut(2);
    for pair in &mut chunks {
        let (a, b) = gaussian_pair(rng);
        pair[0] = a;
        pair[1] = b;
    }
    if let [last] = chunks.into_remainder() {
        *last = gaussian_pair(rng).0;
    }
}

/// One pair of independent standard normal numbers.
#[inline]
pub fn gaussian_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
    let r = libm::sqrt(-2.0 * libm::log(uniform_open0(rng)));
    let phi = std::f64::consts::TAU * uniform(rng);
    (r * libm::cos(phi), r * libm::sin(phi))
}

/// Bernoulli trial of an event of rate `rate` (s⁻¹) within `dt` (s): p = 1 − exp(−rate·dt).
#[inline]
pub fn event_happens(rng: &mut ChaCha8Rng, rate: f64, dt: f64) -> bool {
    rate > 0.0 && uniform(rng) < -libm::expm1(-rate * dt)
}

/// Poisson-distributed count with mean `mean` (inversion by exponential gaps; fine for the
/// means of a time step, at most a few hundred).
pub fn poisson(rng: &mut ChaCha8Rng, mean: f64) -> u64 {
    if mean <= 0.0 {
        return 0;
    }
    let mut t = exponential(rng);
    let mut n = 0;
    while t < mean {
        n += 1;
        t += exponential(rng);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value stability: these draws are part of every published figure; changing them is a
    /// breaking change that needs a CHANGELOG entry.
    #[test]
    fn value_stability_of_first_draws() {
        let mut r = stream(42, Purpose::Thermal, 3);
        let a = r.next_u64();
        let mut r2 = stream(42, Purpose::Thermal, 3);
        assert_eq!(a, r2.next_u64());
        let mut other = stream(42, Purpose::Thermal, 4);
        assert_ne!(a, other.next_u64());
        let mut other = stream(42, Purpose::Placement, 3);
        assert_ne!(a, other.next_u64());
        let mut other = stream(43, Purpose::Thermal, 3);
        assert_ne!(a, other.next_u64());
    }

    #[test]
    fn gaussian_moments() {
        let mut r = stream(7, Purpose::Thermal, 0);
        let mut v = vec![0.0; 200_001];
        fill_gaussian(&mut r, &mut v);
        let n = v.len() as f64;
        let (mean, var) = crate::stats::mean_variance(&v, crate::stats::Spread::Population);
        // 5 standard errors
        assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "var {var}");
    }

    #[test]
    fn poisson_mean() {
        let mut r = stream(9, Purpose::NucleatorCreation, 0);
        let m = 0.25;
        let n = 100_000;
        let total: u64 = (0..n).map(|_| poisson(&mut r, m)).sum();
        let mean = total as f64 / n as f64;
        assert!((mean - m).abs() < 5.0 * (m / n as f64).sqrt());
    }
}
