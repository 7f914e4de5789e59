//! Preconditioned conjugate gradient on the contact-space matrix S by a team of one or two
//! threads, with the same arithmetic either way.
//!
//! S's columns come in three classes (module `dual`): the interiors of the two halves, which S
//! does not couple, then the interface. Every product and sweep does the two interiors (one
//! per thread, or one after the other) and then the interface (on the first thread), and
//! every dot product is the sum of the two members' partial sums, first plus second. One
//! thread runs exactly the operations of two in the same order, so the iterates are
//! bit-identical whatever the thread count. Each member updates and sums the entries of the
//! vectors it computes (the first, its interior and the interface), so that few cache lines
//! travel between the cores. The threads meet at spinning barriers between phases (a phase
//! lasts tens of microseconds; waking a sleeping thread would cost more).

use super::dual::Lower;
use crate::solver::cg::CgInfo;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The operator and the split of its columns and groups.
#[derive(Clone, Copy)]
pub(super) struct Split<'a> {
    pub lower: Lower<'a>,
    /// Columns and groups of the two halves' interiors; the interface follows them.
    pub half_columns: [usize; 2],
    pub half_groups: [usize; 2],
}

impl Split<'_> {
    fn columns(&self) -> usize {
        self.lower.rows()
    }

    /// Columns of class `h` (0, 1: interiors; 2: interface).
    fn class_columns(&self, h: usize) -> Range<usize> {
        let [n0, n1] = self.half_columns;
        [0..n0, n0..n0 + n1, n0 + n1..self.columns()][h].clone()
    }

    fn class_groups(&self, h: usize) -> Range<usize> {
        let [g0, g1] = self.half_groups;
        [0..g0, g0..g0 + g1, g0 + g1..self.lower.groups()][h].clone()
    }

    /// The entries of the vectors member `h` updates and sums: those of its class of columns,
    /// and for the first member also the interface's (which it computes).
    fn owned(&self, h: usize) -> [Range<usize>; 2] {
        let [n0, n1] = self.half_columns;
        match h {
            0 => [0..n0, n0 + n1..self.columns()],
            _ => [n0..n0 + n1, 0..0],
        }
    }
}

/// Vectors of the iteration, kept from solve to solve.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    later: Vec<f64>,
    /// Per half, the backward sweep's group sums and the block products' scratch.
    t: [Vec<f64>; 2],
    spill: [Vec<f64>; 2],
}

/// How the iteration stops: `measure(h, r, complete)` gives half `h`'s part (a sum of squares
/// and whether all of it is within a bound) of the residual that matters, and `judge(sum, all)`
/// the residual to report and whether it is good enough. An incomplete measure may stop as soon
/// as its half alone rules the solve unconverged (the judge then says so from the part it got);
/// a converged solve's measure is always complete.
pub(super) struct Criterion<M, J> {
    pub measure: M,
    pub judge: J,
    pub max_iterations: u32,
}

/// Solves S·x = b from the warm start x with the symmetric block Gauss–Seidel preconditioner,
/// on two workers of `pool` (which must have at least two), or on the calling thread.
pub(super) fn solve<M, J>(
    split: Split<'_>,
    b: &[f64],
    x: &mut [f64],
    ws: &mut Workspace,
    stop: &Criterion<M, J>,
    pool: Option<&rayon::ThreadPool>,
) -> CgInfo
where
    M: Fn(usize, &[f64], bool) -> (f64, bool) + Sync,
    J: Fn(f64, bool) -> (f64, bool) + Sync,
{
    let n = b.len();
    debug_assert_eq!(n, split.columns());
    if b.iter().all(|&v| v == 0.0) {
        x.fill(0.0);
        return CgInfo {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    for v in [&mut ws.r, &mut ws.z, &mut ws.p, &mut ws.q, &mut ws.later] {
        v.clear();
        v.resize(n, 0.0);
    }
    let [t0, t1] = &mut ws.t;
    let [s0, s1] = &mut ws.spill;
    let shared = Vectors {
        x: Shared::new(x),
        r: Shared::new(&mut ws.r),
        z: Shared::new(&mut ws.z),
        p: Shared::new(&mut ws.p),
        q: Shared::new(&mut ws.q),
        later: Shared::new(&mut ws.later),
        t: [Shared::of_vec(t0), Shared::of_vec(t1)],
        spill: [Shared::of_vec(s0), Shared::of_vec(s1)],
    };
    let sums = Sums::default();
    let Some(pool) = pool.filter(|p| p.current_num_threads() >= 2) else {
        let team = Team {
            barrier: None,
            me: 0,
        };
        return iterate(&team, split, b, &shared, &sums, stop);
    };
    // the two members run on the pool's workers (the caller waits): a worker that has just
    // finished the per-filament jobs is still awake to take the second member, and no third
    // thread competes for the cores
    let barrier = SpinBarrier::default();
    let member = |me: usize| {
        // a member that panics (a bug) releases the other from the barrier, which then
        // panics too, instead of leaving it spinning
        let _release = PoisonOnPanic(&barrier);
        let team = Team {
            barrier: Some(&barrier),
            me,
        };
        iterate(&team, split, b, &shared, &sums, stop)
    };
    let (info, theirs) = pool.install(|| rayon::join(|| member(0), || member(1)));
    debug_assert_eq!(info.iterations, theirs.iterations);
    info
}

/// The shared vectors of one solve.
struct Vectors<'a> {
    x: Shared<'a>,
    r: Shared<'a>,
    z: Shared<'a>,
    p: Shared<'a>,
    q: Shared<'a>,
    later: Shared<'a>,
    t: [SharedVec<'a>; 2],
    spill: [SharedVec<'a>; 2],
}

/// Partial sums of the two halves, per reduction.
#[derive(Default)]
struct Sums {
    pq: [AtomicU64; 2],
    rz: [AtomicU64; 2],
    residual: [AtomicU64; 2],
    within: [AtomicU64; 2],
}

fn put(slot: &AtomicU64, v: f64) {
    slot.store(v.to_bits(), Ordering::Relaxed);
}

/// The two halves' partial sums, first plus second.
fn total(slots: &[AtomicU64; 2]) -> f64 {
    f64::from_bits(slots[0].load(Ordering::Relaxed))
        + f64::from_bits(slots[1].load(Ordering::Relaxed))
}

/// The conjugate gradient, run by every member of the team.
fn iterate<M, J>(
    team: &Team<'_>,
    split: Split<'_>,
    b: &[f64],
    v: &Vectors<'_>,
    sums: &Sums,
    stop: &Criterion<M, J>,
) -> CgInfo
where
    M: Fn(usize, &[f64], bool) -> (f64, bool) + Sync,
    J: Fn(f64, bool) -> (f64, bool) + Sync,
{
    // SAFETY (every block below): in each phase a member writes only the ranges that phase
    // gives it (its half's class of columns or half of the vector; everything for the
    // interface, which the first member does while the other waits at the barrier), and
    // reads only vectors that no member writes in that phase. Phases end at a barrier.
    let apply = |from: Shared<'_>, to: Shared<'_>| {
        team.halves(|h| unsafe {
            let cols = split.class_columns(h);
            let base = cols.start;
            let y = to.write(cols.clone());
            y.fill(0.0);
            split.lower.multiply_rows(cols, from.read(), y, base);
        });
        team.lead(|| unsafe {
            let cols = split.class_columns(2);
            let y = to.write(0..to.len);
            y[cols.clone()].fill(0.0);
            split.lower.multiply_rows(cols, from.read(), y, 0);
        });
    };
    let precondition = || {
        team.halves(|h| unsafe {
            let cols = split.class_columns(h);
            let base = cols.start;
            split.lower.forward(
                split.class_groups(h),
                v.r.read(),
                v.z.write(cols),
                base,
                v.spill[h].get(),
            );
        });
        team.lead(|| unsafe {
            let (z, later) = (v.z.write(0..v.z.len), v.later.write(0..v.later.len));
            let spill = v.spill[0].get();
            split
                .lower
                .forward(split.class_groups(2), v.r.read(), z, 0, spill);
            later.fill(0.0);
            split
                .lower
                .backward(split.class_groups(2), z, later, 0, v.t[0].get(), spill);
        });
        team.halves(|h| unsafe {
            let cols = split.class_columns(h);
            let base = cols.start;
            split.lower.backward(
                split.class_groups(h),
                v.z.write(cols.clone()),
                v.later.write(cols),
                base,
                v.t[h].get(),
                v.spill[h].get(),
            );
        });
    };
    let measure = |complete: bool| {
        team.halves(|h| unsafe {
            let (sum, within) = (stop.measure)(h, v.r.read(), complete);
            put(&sums.residual[h], sum);
            put(&sums.within[h], within as u8 as f64);
        });
        let within = total(&sums.within) == 2.0;
        (stop.judge)(total(&sums.residual), within)
    };
    let dot = |a: Shared<'_>, c: Shared<'_>, slots: &[AtomicU64; 2]| {
        team.halves(|h| unsafe {
            let mut s = 0.0;
            for range in split.owned(h) {
                s += a.read()[range.clone()]
                    .iter()
                    .zip(&c.read()[range])
                    .map(|(x, y)| x * y)
                    .sum::<f64>();
            }
            put(&slots[h], s);
        });
        total(slots)
    };

    apply(v.x, v.q);
    team.halves(|h| unsafe {
        for range in split.owned(h) {
            let q = &v.q.read()[range.clone()];
            for ((r, &bi), &qi) in v.r.write(range.clone()).iter_mut().zip(&b[range]).zip(q) {
                *r = bi - qi;
            }
        }
    });
    let (rel, done) = measure(false);
    if done {
        return CgInfo {
            iterations: 0,
            relative_residual: rel,
            converged: true,
        };
    }
    precondition();
    team.halves(|h| unsafe {
        for range in split.owned(h) {
            v.p.write(range.clone()).copy_from_slice(&v.z.read()[range]);
        }
    });
    let mut rz = dot(v.r, v.z, &sums.rz);
    for it in 1..=stop.max_iterations {
        apply(v.p, v.q);
        let pq = dot(v.p, v.q, &sums.pq);
        if !(pq > 0.0) {
            return CgInfo {
                iterations: it,
                relative_residual: measure(true).0,
                converged: false,
            };
        }
        let alpha = rz / pq;
        team.halves(|h| unsafe {
            for range in split.owned(h) {
                let (p, q) = (&v.p.read()[range.clone()], &v.q.read()[range.clone()]);
                for (xi, pi) in v.x.write(range.clone()).iter_mut().zip(p) {
                    *xi += alpha * pi;
                }
                for (ri, qi) in v.r.write(range).iter_mut().zip(q) {
                    *ri -= alpha * qi;
                }
            }
        });
        let (rel, done) = measure(false);
        if done {
            return CgInfo {
                iterations: it,
                relative_residual: rel,
                converged: true,
            };
        }
        precondition();
        let rz_new = dot(v.r, v.z, &sums.rz);
        let beta = rz_new / rz;
        rz = rz_new;
        team.halves(|h| unsafe {
            for range in split.owned(h) {
                let z = &v.z.read()[range.clone()];
                for (pi, zi) in v.p.write(range).iter_mut().zip(z) {
                    *pi = zi + beta * *pi;
                }
            }
        });
    }
    CgInfo {
        iterations: stop.max_iterations,
        relative_residual: measure(true).0,
        converged: false,
    }
}

/// One member of a team of one (`barrier` None: it does both halves) or two.
struct Team<'a> {
    barrier: Option<&'a SpinBarrier>,
    me: usize,
}

impl Team<'_> {
    /// Runs `work` for both halves: this member's, then waits for the other member's.
    fn halves(&self, mut work: impl FnMut(usize)) {
        match self.barrier {
            Some(b) => {
                work(self.me);
                b.wait();
            }
            None => {
                work(0);
                work(1);
            }
        }
    }

    /// Runs `work` on the first member while the other waits.
    fn lead(&self, work: impl FnOnce()) {
        match self.barrier {
            Some(b) => {
                if self.me == 0 {
                    work();
                }
                b.wait();
            }
            None => work(),
        }
    }
}

/// A barrier for two threads that spins (then yields) instead of sleeping.
#[derive(Default)]
struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
    /// A member panicked: waiting would never end.
    poisoned: std::sync::atomic::AtomicBool,
}

/// Poisons the barrier when dropped during a panic.
struct PoisonOnPanic<'a>(&'a SpinBarrier);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poisoned.store(true, Ordering::Release);
        }
    }
}

impl SpinBarrier {
    const MEMBERS: usize = 2;
    const SPINS_BEFORE_YIELD: u32 = 1 << 14;

    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == Self::MEMBERS {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            assert!(
                !self.poisoned.load(Ordering::Acquire),
                "the other thread of the contact-space solve panicked"
            );
            if spins < Self::SPINS_BEFORE_YIELD {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// A slice of f64 the members of a team share (see the SAFETY note in `iterate`).
#[derive(Clone, Copy)]
struct Shared<'a> {
    ptr: *mut f64,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [f64]>,
}

// SAFETY: access is coordinated by the phases and barriers of `iterate`.
unsafe impl Send for Shared<'_> {}
unsafe impl Sync for Shared<'_> {}

impl<'a> Shared<'a> {
    fn new(v: &'a mut [f64]) -> Self {
        Shared {
            ptr: v.as_mut_ptr(),
            len: v.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    fn of_vec(v: &'a mut Vec<f64>) -> SharedVec<'a> {
        SharedVec(v as *mut Vec<f64>, std::marker::PhantomData)
    }

    /// SAFETY: no member writes this vector during the phase.
    unsafe fn read(&self) -> &'a [f64] {
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }

    /// SAFETY: no other member reads or writes `range` during the phase.
    unsafe fn write(&self, range: Range<usize>) -> &'a mut [f64] {
        assert!(range.start <= range.end && range.end <= self.len);
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }
}

/// A scratch vector owned by one half (so by one member at a time).
#[derive(Clone, Copy)]
struct SharedVec<'a>(*mut Vec<f64>, std::marker::PhantomData<&'a mut Vec<f64>>);

// SAFETY: each half's scratch is used only by the member doing that half (the interface
// phase uses half 0's, on the member that does half 0).
unsafe impl Send for SharedVec<'_> {}
unsafe impl Sync for SharedVec<'_> {}

impl<'a> SharedVec<'a> {
    /// SAFETY: only the member doing this half uses it during the phase.
    unsafe fn get(&self) -> &'a mut Vec<f64> {
        unsafe { &mut *self.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A member that panics releases the other from the barrier (it panics too) instead of
    /// leaving it spinning, so the panic reaches the caller.
    #[test]
    fn a_panicking_member_does_not_leave_the_other_waiting() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let barrier = SpinBarrier::default();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| {
                rayon::join(
                    || {
                        let _release = PoisonOnPanic(&barrier);
                        barrier.wait();
                    },
                    || {
                        let _release = PoisonOnPanic(&barrier);
                        panic!("a bug in one member");
                    },
                )
            })
        }));
        assert!(result.is_err());
    }

    /// Two members pass the barrier in step: each sees the other's writes of the last phase.
    #[test]
    fn the_barrier_orders_the_phases() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let barrier = SpinBarrier::default();
        let slots = [AtomicUsize::new(0), AtomicUsize::new(0)];
        let member = |me: usize| {
            for phase in 1..=1000 {
                slots[me].store(phase, Ordering::Relaxed);
                barrier.wait();
                assert_eq!(slots[1 - me].load(Ordering::Relaxed), phase);
                barrier.wait();
            }
        };
        pool.install(|| rayon::join(|| member(0), || member(1)));
    }
}
