//! Plus-end growth: the length changes by v(f)·dt, the chain is extended along its last segment
//! (or cut back along itself) and resampled at equal spacing, adding or removing a vertex when
//! the spacing leaves [2/3, 4/3] of the target segmentation. The minus end does not move; a
//! clamped filament keeps its first segment along the clamp direction.

use crate::model::filament::vertices_for;
use nalgebra::Vector3;

/// Shortest filament kept (µm): a filament that shrinks below this is removed.
pub const MIN_LENGTH: f64 = 1e-3;

/// Vertex count after a length change, with hysteresis around the target segmentation.
pub fn next_vertex_count(current: u32, length: f64, segmentation: f64) -> u32 {
    let b = length / (current - 1) as f64;
    if b > segmentation * 4.0 / 3.0 || (b < segmentation * 2.0 / 3.0 && current > 2) {
        vertices_for(length, segmentation)
    } else {
        current
    }
}

/// Writes into `out` the `new_count` vertices of the chain `old` (contour length `old_length`)
/// changed to contour length `new_length`, at equal arc-length spacing.
pub fn resample(
    old: &[Vector3<f64>],
    old_length: f64,
    new_length: f64,
    new_count: u32,
    anchor: Option<Vector3<f64>>,
    out: &mut Vec<Vector3<f64>>,
) {
    let n = old.len();
    let b = old_length / (n - 1) as f64;
    let tip_dir = {
        let d = old[n - 1] - old[n - 2];
        let l = d.norm();
        if l > 0.0 {
            d / l
        } else {
            Vector3::z()
        }
    };
    let m = new_count as usize;
    let spacing = new_length / (m - 1) as f64;
    let start = out.len();
    // point at arc length s along the old chain (segment length b), extended past the tip
    let at = |s: f64| -> Vector3<f64> {
        if s >= old_length {
            return old[n - 1] + tip_dir * (s - old_length);
        }
        let k = ((s / b).floor() as usize).min(n - 2);
        let u = (s - k as f64 * b) / b;
        old[k] + (old[k + 1] - old[k]) * u
    };
    for k in 0..m {
        out.push(at(k as f64 * spacing));
    }
    out[start] = old[0];
    if let Some(u) = anchor {
        out[start + 1] = old[0] + u * spacing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_chain_grows_straight_with_equal_spacing() {
        let old: Vec<_> = (0..4)
            .map(|i| Vector3::new(0.0, 0.0, 0.03 * i as f64))
            .collect();
        let mut out = Vec::new();
        let n = next_vertex_count(4, 0.13, 0.03);
        assert_eq!(n, 5);
        resample(&old, 0.09, 0.13, n, None, &mut out);
        assert_eq!(out.len(), 5);
        for (k, p) in out.iter().enumerate() {
            assert!((p.z - 0.13 / 4.0 * k as f64).abs() < 1e-15);
        }
    }

    #[test]
    fn hysteresis_keeps_count_inside_band() {
        assert_eq!(next_vertex_count(11, 0.3, 0.03), 11);
        assert_eq!(next_vertex_count(11, 0.39, 0.03), 11);
        assert_eq!(next_vertex_count(11, 0.41, 0.03), 15);
        assert_eq!(next_vertex_count(3, 0.02, 0.03), 2);
        assert_eq!(next_vertex_count(2, 0.001, 0.03), 2);
    }
}
