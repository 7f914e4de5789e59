//! A uniform cell list of segments binned by midpoint, rebuilt every step by a counting sort.
//! Pairs come out in a fixed order (cell by cell, then by segment index), so everything built
//! from them is deterministic.

use nalgebra::Vector3;

/// Cell list over segment midpoints.
#[derive(Debug, Clone, Default)]
pub struct SegmentGrid {
    origin: Vector3<f64>,
    cell: f64,
    dims: [usize; 3],
    cell_of: Vec<u32>,
    starts: Vec<u32>,
    sorted: Vec<u32>,
    /// The midpoints in `sorted` order (the pair loops read them sequentially).
    sorted_points: Vec<Vector3<f64>>,
    /// Pairs farther apart than this (the requested cell size, µm) are not visited.
    reach: f64,
    /// Fill cursors of `build` (kept to reuse their storage).
    fill: Vec<u32>,
}

/// Most cells per binned item before the cell size is enlarged (bounds memory for sparse
/// scenes).
const MAX_CELLS_PER_ITEM: usize = 8;

impl SegmentGrid {
    /// Bins `midpoints` into cubic cells of side at least `cell` (µm).
    pub fn build(&mut self, midpoints: &[Vector3<f64>], cell: f64) {
        let n = midpoints.len();
        self.cell_of.clear();
        self.sorted.clear();
        self.starts.clear();
        self.sorted_points.clear();
        self.reach = cell;
        if n == 0 {
            self.dims = [0; 3];
            return;
        }
        let mut lo = midpoints[0];
        let mut hi = midpoints[0];
        for p in midpoints {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let mut size = cell;
        let dims = loop {
            let d = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / size).floor() as usize) + 1);
            if d[0] * d[1] * d[2] <= MAX_CELLS_PER_ITEM * n + 27 {
                break d;
            }
            size *= 1.5;
        };
        self.origin = lo;
        self.cell = size;
        self.dims = dims;
        let ncell = dims[0] * dims[1] * dims[2];
        self.starts.resize(ncell + 1, 0);
        for p in midpoints {
            let c = self.cell_index(p);
            self.cell_of.push(c as u32);
            self.starts[c + 1] += 1;
        }
        for c in 0..ncell {
            self.starts[c + 1] += self.starts[c];
        }
        self.sorted.resize(n, 0);
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&self.starts[..ncell]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        self.sorted_points
            .extend(self.sorted.iter().map(|&i| midpoints[i as usize]));
    }

    fn coords(&self, p: &Vector3<f64>) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            let x = ((p[k] - self.origin[k]) / self.cell).floor();
            (x.max(0.0) as usize).min(self.dims[k] - 1)
        })
    }

    fn cell_index(&self, p: &Vector3<f64>) -> usize {
        let [x, y, z] = self.coords(p);
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// Calls `visit(i, j)` (i < j) once for every pair of binned items closer than the cell
    /// size given to [`SegmentGrid::build`], and for no other pair.
    pub fn for_each_pair(&self, visit: impl FnMut(u32, u32)) {
        self.for_each_pair_from_slabs(0..self.slabs(), visit);
    }

    /// Number of cell layers along z (0 when empty).
    pub fn slabs(&self) -> usize {
        self.dims[2]
    }

    /// [`SegmentGrid::for_each_pair`] restricted to the pairs whose first cell (in the visiting
    /// order) lies in the z layers `slabs`: disjoint ranges visit disjoint pairs, and the
    /// layers in order visit them in the order of [`SegmentGrid::for_each_pair`].
    pub fn for_each_pair_from_slabs(
        &self,
        slabs: std::ops::Range<usize>,
        mut visit: impl FnMut(u32, u32),
    ) {
        let ids = &self.sorted;
        self.for_each_sorted_pair_from_slabs(slabs, |k, l| {
            visit(ids[k].min(ids[l]), ids[k].max(ids[l]))
        });
    }

    /// The items in cell order: the item at each sorted position.
    pub fn sorted(&self) -> &[u32] {
        &self.sorted
    }

    /// [`SegmentGrid::for_each_pair_from_slabs`] by sorted positions (k, l) instead of items
    /// (item `sorted()[k]`), in the same order: data laid out in cell order is then read from
    /// nearby memory.
    pub fn for_each_sorted_pair_from_slabs(
        &self,
        slabs: std::ops::Range<usize>,
        mut visit: impl FnMut(usize, usize),
    ) {
        let [nx, ny, nz] = self.dims;
        if nx == 0 {
            return;
        }
        let reach2 = self.reach * self.reach;
        let pts = &self.sorted_points;
        let range = |c: usize| self.starts[c] as usize..self.starts[c + 1] as usize;
        for z in slabs.start..slabs.end.min(nz) {
            for y in 0..ny {
                for x in 0..nx {
                    let c = (z * ny + y) * nx + x;
                    let a = range(c);
                    if a.is_empty() {
                        continue;
                    }
                    // same cell
                    for k in a.clone() {
                        for l in k + 1..a.end {
                            if (pts[k] - pts[l]).norm_squared() <= reach2 {
                                visit(k, l);
                            }
                        }
                    }
                    // the 13 forward neighbours
                    for (dx, dy, dz) in FORWARD {
                        let (xx, yy, zz) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                        if xx < 0 || yy < 0 || zz < 0 {
                            continue;
                        }
                        let (xx, yy, zz) = (xx as usize, yy as usize, zz as usize);
                        if xx >= nx || yy >= ny || zz >= nz {
                            continue;
                        }
                        let b = range((zz * ny + yy) * nx + xx);
                        for k in a.clone() {
                            let p = pts[k];
                            for l in b.clone() {
                                if (p - pts[l]).norm_squared() <= reach2 {
                                    visit(k, l);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

const FORWARD: [(i64, i64, i64); 13] = [
    (1, 0, 0),
    (-1, 1, 0),
    (0, 1, 0),
    (1, 1, 0),
    (-1, -1, 1),
    (0, -1, 1),
    (1, -1, 1),
    (-1, 0, 1),
    (0, 0, 1),
    (1, 0, 1),
    (-1, 1, 1),
    (0, 1, 1),
    (1, 1, 1),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_close_pair() {
        // pseudo-random points
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<Vector3<f64>> = (0..500)
            .map(|_| Vector3::new(next(), next(), 0.3 * next()))
            .collect();
        let cut = 0.07;
        let mut grid = SegmentGrid::default();
        grid.build(&pts, cut);
        let mut found = Vec::new();
        grid.for_each_pair(|i, j| {
            if (pts[i as usize] - pts[j as usize]).norm() < cut {
                found.push((i, j));
            }
        });
        found.sort();
        let mut brute = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if (pts[i] - pts[j]).norm() < cut {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(found, brute);
    }
}
