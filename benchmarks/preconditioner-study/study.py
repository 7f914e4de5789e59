"""Iterations of the contact-space CG under other preconditioners, on solves dumped by
`dump.patch` (README.md here). Usage: python study.py DUMP_DIR [SOLVE ...] [--schwarz]

Every variant solves the same S*mu = b from the same warm start and stops on the engine's own
test (the full system's residual, max-norm against the Brownian bound, or the 2-norm
tolerance), so the counts compare with the engine's `cg_iterations`."""
import sys, time
import numpy as np, scipy.sparse as sp, scipy.sparse.linalg as spl
from scipy.sparse.csgraph import connected_components


def load(d, k):
    r = lambda n, t: np.fromfile(f"{d}/{k}_{n}.bin", dtype=t)
    start = r("start", np.uint32).astype(np.int64)
    col = r("column", np.uint32).astype(np.int64)
    val, rhs, mu = r("value", np.float64), r("rhs", np.float64), r("mu", np.float64)
    groups = r("groups", np.uint32).astype(np.int64)
    touched = r("touched", np.uint32).astype(np.int64)
    ts = r("term_start", np.uint32).astype(np.int64)
    terms = r("terms", np.float64).reshape(-1, 4)
    mob, stop = r("mobility", np.float64), r("stop", np.float64)
    cols = r("cols", np.float64).reshape(-1, 4)
    n = len(rhs)
    low = sp.csr_matrix((val, (np.repeat(np.arange(n), np.diff(start)), col)), shape=(n, n))
    S = (low + low.T - sp.diags(low.diagonal())).tocsr()
    trow = np.repeat(np.arange(len(touched)), np.diff(ts))
    c = terms[:, 0].astype(np.int64)
    G = sp.csr_matrix((terms[:, 1:].T.ravel(),
                       (np.concatenate([3 * trow, 3 * trow + 1, 3 * trow + 2]), np.tile(c, 3))),
                      shape=(3 * len(touched), n))
    return dict(S=S, b=rhs, mu=mu, groups=groups, G=G, m=np.repeat(mob[3 * touched], 3),
                tol=stop[0], rhs_norm=stop[1], bound=stop[2], omega=stop[3],
                f0=cols[:, 0].astype(np.int64), f1=cols[:, 1].astype(np.int64))


def converged(P, r):
    """The engine's test: the full system's residual -G*K*r_S."""
    e = -(P["G"] @ r)
    rel = np.linalg.norm(e) / P["rhs_norm"]
    return rel <= P["tol"] or (P["bound"] > 0 and np.all(np.abs(e * P["m"]) <= P["bound"]))


def pcg(P, M, maxit=3000, keep=()):
    S, x = P["S"], P["mu"].copy()
    r = P["b"] - S @ x
    kept = {}
    if converged(P, r):
        return 0, kept
    z = M(r); p = z.copy(); rz = r @ z
    for it in range(1, maxit + 1):
        q = S @ p; a = rz / (p @ q)
        x += a * p; r -= a * q
        if it in keep:
            kept[it] = x.copy()
        if converged(P, r):
            return it, kept
        z = M(r); rz2 = r @ z; p = z + (rz2 / rz) * p; rz = rz2
    return maxit, kept


def block_ssor(S, labels, omega):
    """Symmetric block Gauss-Seidel/SSOR, one block per label, blocks in label order."""
    n = S.shape[0]
    perm = np.lexsort((np.arange(n), labels))
    Sp, lab = S[perm][:, perm].tocoo(), labels[perm]
    same = lab[Sp.row] == lab[Sp.col]
    D = sp.csr_matrix((Sp.data[same], (Sp.row[same], Sp.col[same])), shape=(n, n))
    low = (~same) & (Sp.row > Sp.col)
    L = sp.csr_matrix((Sp.data[low], (Sp.row[low], Sp.col[low])), shape=(n, n))
    E = (D + omega * L).tocsc()
    opts = dict(permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    FE, FET = spl.splu(E, **opts), spl.splu(E.T.tocsc(), **opts)

    def M(r):
        y = FET.solve(D @ FE.solve(r[perm]) * ((2 - omega) / omega))
        out = np.empty(n); out[perm] = y
        return out
    return M


def star_schwarz(P):
    """Symmetric multiplicative Schwarz: one exact block per filament over all its columns
    (each column in the blocks of both its filaments), filaments forward then backward."""
    S = P["S"].tocsc(); n = S.shape[0]
    stars = {}
    for c, (a, b) in enumerate(zip(P["f0"], P["f1"])):
        stars.setdefault(a, []).append(c)
        if b != a:
            stars.setdefault(b, []).append(c)
    blocks = []
    for f in sorted(stars):
        s = np.array(stars[f]); Sb = S[:, s]
        blocks.append((s, Sb.tocsr(), np.linalg.inv(Sb[s].toarray())))

    def M(r):
        x, res = np.zeros(n), r.copy()
        for s, Sb, inv in blocks + blocks[::-1]:
            d = inv @ res[s]; x[s] += d; res -= Sb @ d
        return x
    return M


def colouring(P, gid):
    """Greedy colours of the pair groups (two groups sharing a filament differ)."""
    first = P["groups"][:-1]
    colour, used = np.empty(len(first), np.int64), {}
    for g, c in enumerate(first):
        a, b = P["f0"][c], P["f1"][c]
        forbidden = used.get(a, set()) | used.get(b, set())
        k = 0
        while k in forbidden:
            k += 1
        colour[g] = k
        used.setdefault(a, set()).add(k); used.setdefault(b, set()).add(k)
    return colour


def reference_solution(P, M, rtol=1e-13):
    """S^-1 b to near rounding, by the same PCG run far past the engine's test."""
    S, b = P["S"], P["b"]
    x = P["mu"].copy(); r = b - S @ x; z = M(r); p = z.copy(); rz = r @ z
    while np.linalg.norm(r) > rtol * np.linalg.norm(b):
        q = S @ p; a = rz / (p @ q); x += a * p; r -= a * q
        z = M(r); rz2 = r @ z; p = z + (rz2 / rz) * p; rz = rz2
    return x


def lanczos_condition(P, M, steps=120):
    """Extreme eigenvalues of M^-1 S from the CG coefficients (Lanczos), from a zero start."""
    S, b = P["S"], P["b"]
    x = np.zeros_like(b); r = b.copy(); z = M(r); p = z.copy(); rz = r @ z
    al, be = [], []
    for _ in range(steps):
        q = S @ p; a = rz / (p @ q); r -= a * q; z = M(r); rz2 = r @ z
        al.append(a); be.append(rz2 / rz); p = z + be[-1] * p; rz = rz2
    T = np.diag([1 / al[i] + (be[i - 1] / al[i - 1] if i else 0) for i in range(steps)])
    for i in range(steps - 1):
        T[i, i + 1] = T[i + 1, i] = np.sqrt(be[i]) / al[i]
    return np.linalg.eigvalsh(T)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    d, solves = args[0], [int(k) for k in args[1:]] or [0]
    for k in solves:
        P = load(d, k); S = P["S"]; n = S.shape[0]; om = P["omega"]
        gid = np.repeat(np.arange(len(P["groups"]) - 1), np.diff(P["groups"]))
        print(f"solve {k}: {n} columns, {S.nnz / n:.1f} entries per row of S, "
              f"{len(P['groups']) - 1} pair groups, omega {om}")
        rows = [("pair blocks, SSOR omega %.2f (the engine)" % om, lambda: block_ssor(S, gid, om))]
        for w in (0.5, 1.0):
            rows.append((f"pair blocks, SSOR omega {w}", lambda w=w: block_ssor(S, gid, w)))
        rows += [
            ("point Jacobi", lambda: (lambda r, dg=S.diagonal(): r / dg)),
            ("filament blocks (a column in its first filament's), SSOR", lambda: block_ssor(S, P["f0"], om)),
            ("pair blocks in random order", lambda: block_ssor(S, np.random.default_rng(1).permutation(gid.max() + 1)[gid], om)),
            ("pair blocks by colour", lambda: block_ssor(S, np.lexsort((np.arange(gid.max() + 1), colouring(P, gid))).argsort()[gid], om)),
        ]
        try:
            import pyamg
            rows += [("smoothed-aggregation AMG V-cycle", lambda: (lambda ml: (lambda r: ml @ r))(pyamg.smoothed_aggregation_solver(S).aspreconditioner())),
                     ("Ruge-Stuben AMG V-cycle", lambda: (lambda ml: (lambda r: ml @ r))(pyamg.ruge_stuben_solver(S).aspreconditioner()))]
        except ImportError:
            print("  (pyamg not installed: AMG rows skipped)")
        if "--schwarz" in sys.argv:
            rows.append(("filament stars, symmetric multiplicative Schwarz", lambda: star_schwarz(P)))
        for name, make in rows:
            t = time.time(); it, _ = pcg(P, make())
            print(f"  {name:58s} {it:5d} iterations  ({time.time() - t:.1f} s)", flush=True)
        M = block_ssor(S, gid, om)
        ev = lanczos_condition(P, M)
        print(f"  engine's preconditioner: Lanczos eigenvalues of M^-1 S {ev[0]:.2e} .. {ev[-1]:.2e}"
              f" (condition {ev[-1] / ev[0]:.0f}); lowest six {np.array2string(ev[:6], precision=4)}")
        exact = reference_solution(P, M)
        _, kept = pcg(P, M, keep=(10, 30))
        for it, x in sorted(kept.items()):
            e = x - exact; w = np.abs(e * (S @ e)); order = np.argsort(w)[::-1]; top = order[: n // 100]
            ncomp, lab = connected_components(S[top][:, top] != 0)
            print(f"  error after {it} iterations: {w[top].sum() / w.sum():.0%} of its energy on 1% of the "
                  f"columns, in {ncomp} clusters (largest {np.bincount(lab).max()} columns)")


if __name__ == "__main__":
    main()
