//! Preconditioned conjugate gradient on the contact-space matrix S by a team of one or two
//! threads, with the same arithmetic either way.
//!
//! S's columns come in five classes (module `dual`): the interiors of the two halves, which S
//! does not couple, the interface's two parts, which S does not couple either, and the mixed
//! rest. Every sweep does the two interiors (one per thread, or one after the other), the two
//! parts likewise, and the mixed rest on the first thread (in that order forward, in the
//! reverse order backward), and
//! every dot product is the sum of the two members' partial sums, first plus second. One
//! thread runs exactly the operations of two in the same order, so the iterates are
//! bit-identical whatever the thread count. Each member updates and sums the entries of the
//! vectors it computes (the first: its interior, the first part and the mixed rest), so that few cache lines
//! travel between the cores. The threads meet at spinning barriers between phases (a phase
//! lasts tens of microseconds; waking a sleeping thread would cost more).

use super::dual::Lower;
use crate::solver::cg::CgInfo;
use std::cell::Cell;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The operator and the split of its columns and groups.
#[derive(Clone, Copy)]
pub(super) struct Split<'a> {
    pub lower: Lower<'a>,
    /// Columns and groups of classes 0–3 (module `dual`: the two halves' interiors, then the
    /// interface's two parts); the mixed interface, [`MIXED`], follows them.
    pub class_columns: [usize; 4],
    pub class_groups: [usize; 4],
}

/// The class of the interface's columns between filaments of both parts (the last class).
pub(super) const MIXED: usize = 4;

impl Split<'_> {
    fn columns(&self) -> usize {
        self.lower.rows()
    }

    /// The range of class `k` (0, 1: interiors; 2, 3: the interface's parts; 4: mixed) among
    /// `total` items whose classes 0–3 have the given sizes.
    fn class_range(sizes: [usize; 4], total: usize, k: usize) -> Range<usize> {
        let start: usize = sizes[..k.min(4)].iter().sum();
        let end = if k < 4 { start + sizes[k] } else { total };
        start..end
    }

    /// Columns of class `k`.
    fn class_columns(&self, k: usize) -> Range<usize> {
        Self::class_range(self.class_columns, self.columns(), k)
    }

    /// Groups of class `k`.
    fn class_groups(&self, k: usize) -> Range<usize> {
        Self::class_range(self.class_groups, self.lower.groups(), k)
    }

    /// The classes member `h` updates and sums (the first: its interior, the interface's
    /// first part and the mixed one; the second: its interior and the second part).
    fn owned_classes(h: usize) -> &'static [usize] {
        match h {
            0 => &[0, 2, MIXED],
            _ => &[1, 3],
        }
    }

    /// The entries of the vectors member `h` updates and sums, with their groups.
    fn owned(&self, h: usize) -> impl Iterator<Item = (Range<usize>, Range<usize>)> + '_ {
        Self::owned_classes(h)
            .iter()
            .map(|&k| (self.class_columns(k), self.class_groups(k)))
    }
}

/// Vectors of the iteration, kept from solve to solve.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    /// The transformed residual r̃ = E⁻¹·r, its preconditioned z̃ = D·r̃ and direction p̃.
    rt: Vec<f64>,
    zt: Vec<f64>,
    pt: Vec<f64>,
    /// The direction in the space of S, p = E⁻ᵀ·p̃, and the product q = Ẽ·p̃.
    p: Vec<f64>,
    q: Vec<f64>,
    /// Right-hand side of the forward sweep; holds the untransformed residual at the start.
    w: Vec<f64>,
    /// The backward sweep's sums for the earlier groups; those of the interface's second part,
    /// which it sweeps beside the first, in their own buffer.
    later: Vec<f64>,
    later2: Vec<f64>,
    /// Per half, the block products' scratch and the residual entries computed by the
    /// stopping test in the current iteration (with the iteration that computed each).
    spill: [Vec<f64>; 2],
    cache: [Vec<f64>; 2],
    stamp: [Vec<u32>; 2],
}

/// The residual r = b − S·μ of the current iterate, entry by entry, for the stopping test.
pub(super) enum Residual<'a> {
    /// Stored as it is (the start of the solve).
    Plain(&'a [f64]),
    /// From the transformed residual: r = E·r̃ = z̃ + ω·L·r̃, each entry computed on first use
    /// in the iteration and kept in `cache` (the test reads an entry once per vertex of its
    /// column, and most iterations read only a few).
    Transformed {
        lower: Lower<'a>,
        rt: &'a [f64],
        zt: &'a [f64],
        cache: &'a [Cell<f64>],
        stamp: &'a [Cell<u32>],
        iteration: u32,
    },
}

impl Residual<'_> {
    /// Entry `c` of the residual.
    pub(super) fn at(&self, c: usize) -> f64 {
        match self {
            Residual::Plain(r) => r[c],
            Residual::Transformed {
                lower,
                rt,
                zt,
                cache,
                stamp,
                iteration,
            } => {
                if stamp[c].get() == *iteration {
                    return cache[c].get();
                }
                let r = zt[c] + lower.relaxation() * lower.below_group(c, rt);
                cache[c].set(r);
                stamp[c].set(*iteration);
                r
            }
        }
    }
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

/// Solves S·x = b from the warm start x by conjugate gradient preconditioned with the
/// symmetric block Gauss–Seidel (SSOR) M = E·D⁻¹·Eᵀ, E = D + ω·L (D the groups' diagonal
/// blocks, L the strictly lower part of S between groups), on two workers of `pool` (which
/// must have at least two), or on the calling thread.
///
/// It runs in Eisenstat's form: CG on Ẽ = E⁻¹·S·E⁻ᵀ preconditioned by D, which has the
/// same iterates as the preconditioned CG on S. Since S = (E + Eᵀ)/ω − (2 − ω)/ω·D,
/// Ẽ·p̃ = p/ω + E⁻¹·(p̃/ω − (2 − ω)/ω·D·p) with p = E⁻ᵀ·p̃: one backward and one forward sweep
/// per iteration, and no product with S. The iterate is kept in the space of S (x += α·p),
/// and the stopping test reads the residual through [`Residual`].
pub(super) fn solve<M, J>(
    split: Split<'_>,
    b: &[f64],
    x: &mut [f64],
    ws: &mut Workspace,
    stop: &Criterion<M, J>,
    pool: Option<&rayon::ThreadPool>,
) -> CgInfo
where
    M: Fn(usize, &Residual<'_>, bool) -> (f64, bool) + Sync,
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
    for v in [
        &mut ws.rt,
        &mut ws.zt,
        &mut ws.pt,
        &mut ws.p,
        &mut ws.q,
        &mut ws.w,
        &mut ws.later,
        &mut ws.later2,
    ] {
        v.clear();
        v.resize(n, 0.0);
    }
    for h in 0..2 {
        ws.cache[h].clear();
        ws.cache[h].resize(n, 0.0);
        ws.stamp[h].clear();
        ws.stamp[h].resize(n, 0);
    }
    let warm = x.iter().any(|&v| v != 0.0);
    let [s0, s1] = &mut ws.spill;
    let [c0, c1] = &mut ws.cache;
    let [t0, t1] = &mut ws.stamp;
    let shared = Vectors {
        x: Shared::new(x),
        rt: Shared::new(&mut ws.rt),
        zt: Shared::new(&mut ws.zt),
        pt: Shared::new(&mut ws.pt),
        p: Shared::new(&mut ws.p),
        q: Shared::new(&mut ws.q),
        w: Shared::new(&mut ws.w),
        later: Shared::new(&mut ws.later),
        later2: Shared::new(&mut ws.later2),
        spill: [SharedVec::of(s0), SharedVec::of(s1)],
        cache: [SharedVec::of(c0), SharedVec::of(c1)],
        stamp: [SharedVec::of(t0), SharedVec::of(t1)],
    };
    let sums = Sums::default();
    let Some(pool) = pool.filter(|p| p.current_num_threads() >= 2) else {
        let team = Team {
            barrier: None,
            me: 0,
        };
        return iterate(&team, split, b, warm, &shared, &sums, stop);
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
        iterate(&team, split, b, warm, &shared, &sums, stop)
    };
    let (info, theirs) = pool.install(|| rayon::join(|| member(0), || member(1)));
    debug_assert_eq!(info.iterations, theirs.iterations);
    info
}

/// The shared vectors of one solve.
struct Vectors<'a> {
    x: Shared<'a>,
    rt: Shared<'a>,
    zt: Shared<'a>,
    pt: Shared<'a>,
    p: Shared<'a>,
    q: Shared<'a>,
    w: Shared<'a>,
    later: Shared<'a>,
    later2: Shared<'a>,
    spill: [SharedVec<'a, f64>; 2],
    cache: [SharedVec<'a, f64>; 2],
    stamp: [SharedVec<'a, u32>; 2],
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
fn iterate<'a, M, J>(
    team: &Team<'_>,
    split: Split<'a>,
    b: &[f64],
    warm: bool,
    v: &Vectors<'a>,
    sums: &Sums,
    stop: &Criterion<M, J>,
) -> CgInfo
where
    M: Fn(usize, &Residual<'_>, bool) -> (f64, bool) + Sync,
    J: Fn(f64, bool) -> (f64, bool) + Sync,
{
    // SAFETY (every block below): in each phase a member writes only the ranges that phase
    // gives it (its half's class of columns, or the columns it owns; everything for the
    // interface, which the first member does while the other waits at the barrier), and
    // reads only what it writes or what no member writes in that phase. Phases end at a
    // barrier.
    let lower = split.lower;
    let omega = lower.relaxation();
    let inverse_omega = 1.0 / omega;
    let measure = |residual: &dyn Fn(usize) -> Residual<'a>, complete: bool| {
        team.halves(|h| {
            let (sum, within) = (stop.measure)(h, &residual(h), complete);
            put(&sums.residual[h], sum);
            put(&sums.within[h], within as u8 as f64);
        });
        let within = total(&sums.within) == 2.0;
        (stop.judge)(total(&sums.residual), within)
    };
    let transformed = |iteration: u32| {
        move |h: usize| unsafe {
            Residual::Transformed {
                lower,
                rt: v.rt.read(),
                zt: v.zt.read(),
                cache: Cell::from_mut(v.cache[h].get().as_mut_slice()).as_slice_of_cells(),
                stamp: Cell::from_mut(v.stamp[h].get().as_mut_slice()).as_slice_of_cells(),
                iteration,
            }
        }
    };
    // z̃ = D·r̃ over member h's columns; returns its part of r̃·z̃
    let precondition = |h: usize| unsafe {
        let mut rz = 0.0;
        for (cols, groups) in split.owned(h) {
            let rt = v.rt.slice(cols.clone());
            let zt = v.zt.write(cols.clone());
            lower.block_product(groups, rt, zt, cols.start, v.spill[h].get());
            rz += rt.iter().zip(zt.iter()).map(|(a, b)| a * b).sum::<f64>();
        }
        rz
    };
    // the forward sweep (D + ω·L)·y = x over the interface, the interiors' y given: its two
    // parts at once (each reads the interiors and itself), then the mixed part
    let interiors = split.class_columns(0).start..split.class_columns(1).end;
    let forward_interface = |x: Shared<'_>, y: Shared<'_>| {
        team.halves(|h| unsafe {
            let cols = split.class_columns(2 + h);
            lower.forward(
                split.class_groups(2 + h),
                x.slice(cols.clone()),
                y.slice(interiors.clone()),
                y.write(cols.clone()),
                cols.start,
                v.spill[h].get(),
            );
        });
        team.lead(|| unsafe {
            let out = y.write(0..y.len);
            lower.forward(
                split.class_groups(MIXED),
                x.read(),
                &[],
                out,
                0,
                v.spill[0].get(),
            );
        });
    };

    // r = b − S·x (b itself from a zero start), kept in w for the test and the sweep
    if warm {
        team.halves(|h| unsafe {
            let cols = split.class_columns(h);
            let y = v.q.write(cols.clone());
            y.fill(0.0);
            lower.multiply_rows(cols.clone(), v.x.read(), y, cols.start);
        });
        team.lead(|| unsafe {
            let cols = split.class_columns(2).start..split.columns();
            let y = v.q.write(0..v.q.len);
            y[cols.clone()].fill(0.0);
            lower.multiply_rows(cols, v.x.read(), y, 0);
        });
    }
    team.halves(|h| unsafe {
        for (range, _) in split.owned(h) {
            let q = v.q.slice(range.clone());
            for ((w, &bi), &qi) in v.w.write(range.clone()).iter_mut().zip(&b[range]).zip(q) {
                *w = bi - qi;
            }
        }
    });
    let (rel, done) = measure(&|_| Residual::Plain(unsafe { v.w.read() }), false);
    if done {
        return CgInfo {
            iterations: 0,
            relative_residual: rel,
            converged: true,
        };
    }
    // r̃ = E⁻¹·r, z̃ = D·r̃
    team.halves(|h| unsafe {
        let cols = split.class_columns(h);
        let w = v.w.slice(cols.clone());
        let rt = v.rt.write(cols.clone());
        lower.forward(
            split.class_groups(h),
            w,
            &[],
            rt,
            cols.start,
            v.spill[h].get(),
        );
    });
    forward_interface(v.w, v.rt);
    team.halves(|h| put(&sums.rz[h], precondition(h)));
    let mut rz = total(&sums.rz);
    let mut beta = 0.0;
    // for the columns of class k: p̃ = z̃ + β·p̃ (β = 0 the first time), then the backward
    // sweep p = E⁻ᵀ·p̃, which also sets the forward sweep's input w. The sums for earlier
    // groups gather in `later`, and those the interface's second part sends in `later2`
    // (its sweep runs beside the first part's, and both reach the interiors): the mixed
    // part hands the second part its sums so far, and each interior adds the two.
    let direction = |k: usize, beta: f64| unsafe {
        let cols = split.class_columns(k);
        let spill = v.spill[k % 2].get();
        let pt = v.pt.write(cols.clone());
        for (pi, zi) in pt.iter_mut().zip(v.zt.slice(cols.clone())) {
            *pi = zi + beta * *pi;
        }
        let (p, w) = (v.p.write(cols.clone()), v.w.write(cols.clone()));
        let (sums, sums_base) = match k {
            0 | 1 => {
                let (later, later2) = (v.later.write(cols.clone()), v.later2.write(cols.clone()));
                for (a, b) in later.iter_mut().zip(later2.iter_mut()) {
                    *a += *b;
                    *b = 0.0;
                }
                (later, cols.start)
            }
            3 => (v.later2.write(0..v.later2.len), 0),
            _ => (v.later.write(0..v.later.len), 0),
        };
        lower.backward(
            split.class_groups(k),
            pt,
            p,
            w,
            cols.start,
            sums,
            sums_base,
            spill,
        );
        sums[cols.start - sums_base..cols.end - sums_base].fill(0.0);
        if k == MIXED {
            let part = split.class_columns(3);
            for (a, b) in sums[part.clone()].iter_mut().zip(v.later2.write(part)) {
                *b = *a;
                *a = 0.0;
            }
        }
    };
    for it in 1..=stop.max_iterations {
        // q = Ẽ·p̃ = p/ω + E⁻¹·w: the backward sweep from the mixed interface down to the
        // interiors, then the forward sweep back up
        team.lead(|| direction(MIXED, beta));
        team.halves(|h| direction(2 + h, beta));
        team.halves(|h| unsafe {
            direction(h, beta);
            let cols = split.class_columns(h);
            let w = v.w.slice(cols.clone());
            let q = v.q.write(cols.clone());
            lower.forward(
                split.class_groups(h),
                w,
                &[],
                q,
                cols.start,
                v.spill[h].get(),
            );
        });
        forward_interface(v.w, v.q);
        team.halves(|h| unsafe {
            let mut pq = 0.0;
            for (range, _) in split.owned(h) {
                let (p, pt) = (v.p.slice(range.clone()), v.pt.slice(range.clone()));
                for ((qi, pi), ti) in v.q.write(range).iter_mut().zip(p).zip(pt) {
                    *qi += pi * inverse_omega;
                    pq += ti * *qi;
                }
            }
            put(&sums.pq[h], pq);
        });
        let pq = total(&sums.pq);
        if !(pq > 0.0) {
            return CgInfo {
                iterations: it,
                relative_residual: measure(&transformed(it), true).0,
                converged: false,
            };
        }
        let alpha = rz / pq;
        // x += α·p, r̃ −= α·q, z̃ = D·r̃
        team.halves(|h| unsafe {
            for (range, _) in split.owned(h) {
                let (p, q) = (v.p.slice(range.clone()), v.q.slice(range.clone()));
                for (xi, pi) in v.x.write(range.clone()).iter_mut().zip(p) {
                    *xi += alpha * pi;
                }
                for (ri, qi) in v.rt.write(range).iter_mut().zip(q) {
                    *ri -= alpha * qi;
                }
            }
            put(&sums.rz[h], precondition(h));
        });
        let rz_new = total(&sums.rz);
        let (rel, done) = measure(&transformed(it), false);
        if done {
            return CgInfo {
                iterations: it,
                relative_residual: rel,
                converged: true,
            };
        }
        beta = rz_new / rz;
        rz = rz_new;
    }
    let last = stop.max_iterations;
    CgInfo {
        iterations: last,
        relative_residual: measure(&transformed(last), true).0,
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

    /// SAFETY: no member writes this vector during the phase.
    unsafe fn read(&self) -> &'a [f64] {
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }

    /// Entries `range`. SAFETY: no member writes them during the phase.
    unsafe fn slice(&self, range: Range<usize>) -> &'a [f64] {
        assert!(range.start <= range.end && range.end <= self.len);
        unsafe { std::slice::from_raw_parts(self.ptr.add(range.start), range.len()) }
    }

    /// SAFETY: no other member reads or writes `range` during the phase.
    unsafe fn write(&self, range: Range<usize>) -> &'a mut [f64] {
        assert!(range.start <= range.end && range.end <= self.len);
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }
}

/// A scratch vector owned by one half (so by one member at a time).
struct SharedVec<'a, T>(*mut Vec<T>, std::marker::PhantomData<&'a mut Vec<T>>);

impl<T> Clone for SharedVec<'_, T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for SharedVec<'_, T> {}

// SAFETY: each half's scratch is used only by the member doing that half (the interface
// phase uses half 0's, on the member that does half 0).
unsafe impl<T: Send> Send for SharedVec<'_, T> {}
unsafe impl<T: Send> Sync for SharedVec<'_, T> {}

impl<'a, T> SharedVec<'a, T> {
    fn of(v: &'a mut Vec<T>) -> Self {
        SharedVec(v as *mut Vec<T>, std::marker::PhantomData)
    }

    /// SAFETY: only the member doing this half uses it during the phase.
    unsafe fn get(&self) -> &'a mut Vec<T> {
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
