"""How the engine's CG meets its stopping test: the full system's residual coordinates still
above the Brownian bound after each iteration. If only a few stayed above it for long, a local
clean-up of those could replace the last iterations. Usage: python tail.py DUMP_DIR [SOLVE ...]"""
import sys
import numpy as np
from study import load, block_ssor


def violations(P, r):
    """Coordinates of the full system's residual -G*K*r_S, as displacements, above the bound."""
    return int(np.count_nonzero(np.abs(-(P["G"] @ r) * P["m"]) > P["bound"]))


def trace(P, M, maxit=3000):
    S, x = P["S"], P["mu"].copy()
    r = P["b"] - S @ x
    z = M(r); p = z.copy(); rz = r @ z
    counts = [violations(P, r)]
    while counts[-1] > 0 and len(counts) <= maxit:
        q = S @ p; a = rz / (p @ q)
        x += a * p; r -= a * q
        counts.append(violations(P, r))
        z = M(r); rz2 = r @ z; p = z + (rz2 / rz) * p; rz = rz2
    return counts


def main():
    d, solves = sys.argv[1], [int(k) for k in sys.argv[2:]] or [0]
    for k in solves:
        P = load(d, k)
        gid = np.repeat(np.arange(len(P["groups"]) - 1), np.diff(P["groups"]))
        counts = trace(P, block_ssor(P["S"], gid, P["omega"]))
        its = len(counts) - 1
        print(f"solve {k}: {P['G'].shape[0]} coordinates, {its} iterations; above the bound after")
        print("   ", ", ".join(f"{i}: {c}" for i, c in enumerate(counts) if i % 8 == 0 or i > its - 6))
        for left in (1000, 100, 10):
            first = next(i for i, c in enumerate(counts) if c <= left)
            print(f"  ≤ {left} coordinates from iteration {first} ({its - first} iterations before the end)")


if __name__ == "__main__":
    main()
