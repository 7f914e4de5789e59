"""CG iterations when the lowest eigenvectors of the preconditioned operator are deflated
(session 14): on a dumped solve small enough for a dense generalised eigenproblem (the loaded
network of README.md), S*v = lambda*M*v with M the engine's SSOR matrix, then deflated PCG
(Saad et al. 2000) with the engine's stopping test from the engine's warm start.
Usage: python deflate.py DUMP_DIR SOLVE K [K ...]   (K: numbers of eigenvectors to deflate)"""
import os, sys, time
import numpy as np, scipy.sparse as sp, scipy.sparse.linalg as spl, scipy.linalg as sla
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study import load, converged, block_ssor


def dpcg(P, M, W, maxit=3000):
    """PCG on S from P's warm start with the columns of W deflated (none if W is empty)."""
    S, x = P["S"], P["mu"].copy()
    AW = S @ W
    Einv = np.linalg.inv(W.T @ AW) if W.shape[1] else np.zeros((0, 0))
    r = P["b"] - S @ x
    x = x + W @ (Einv @ (W.T @ r))
    r = P["b"] - S @ x
    if converged(P, r):
        return 0
    z = M(r); p = z - W @ (Einv @ (AW.T @ z)); rz = r @ z
    for it in range(1, maxit + 1):
        q = S @ p; a = rz / (p @ q)
        x += a * p; r -= a * q
        if converged(P, r):
            return it
        z = M(r); rz2 = r @ z
        p = (rz2 / rz) * p + z - W @ (Einv @ (AW.T @ z)); rz = rz2
    return maxit


def ssor_matrix(S, labels, omega):
    """The SSOR matrix itself (the inverse of block_ssor's M), dense: w/(2-w)*E*D^-1*E^T."""
    n = S.shape[0]
    perm = np.lexsort((np.arange(n), labels))
    Sp, lab = S[perm][:, perm].tocoo(), labels[perm]
    same = lab[Sp.row] == lab[Sp.col]
    D = sp.csr_matrix((Sp.data[same], (Sp.row[same], Sp.col[same])), shape=(n, n)).tocsc()
    low = (~same) & (Sp.row > Sp.col)
    L = sp.csr_matrix((Sp.data[low], (Sp.row[low], Sp.col[low])), shape=(n, n))
    E = (D + omega * L).tocsr()
    Y = E @ spl.splu(D, permc_spec="NATURAL").solve((E.T @ np.eye(n)))
    B = np.empty_like(Y); B[np.ix_(perm, perm)] = Y
    B *= omega / (2 - omega)
    return (B + B.T) / 2


def main():
    d, k, ks = sys.argv[1], int(sys.argv[2]), [int(x) for x in sys.argv[3:]]
    P = load(d, k); S = P["S"]; n = S.shape[0]; om = P["omega"]
    gid = np.repeat(np.arange(len(P["groups"]) - 1), np.diff(P["groups"]))
    M = block_ssor(S, gid, om)
    print(f"solve {k}: {n} columns; the engine's PCG: {dpcg(P, M, np.zeros((n, 0)))} iterations")
    t = time.time()
    vals, vecs = sla.eigh(S.toarray(), ssor_matrix(S, gid, om))
    print(f"eigenproblem in {time.time() - t:.0f} s; lowest eigenvalues "
          f"{np.array2string(vals[:8], precision=4)} ... highest {vals[-1]:.4f}", flush=True)
    for kk in ks:
        W = vecs[:, :kk]
        support = np.mean(np.sum(np.abs(W) > 1e-3 * np.abs(W).max(axis=0), axis=0)) if kk else 0
        print(f"  {kk:4d} deflated (next eigenvalue {vals[kk]:.4f}; mean support {support:.0f} "
              f"columns): {dpcg(P, M, W)} iterations", flush=True)


if __name__ == "__main__":
    main()
