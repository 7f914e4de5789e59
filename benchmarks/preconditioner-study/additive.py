"""Additive overlapping Schwarz over the filaments' stars (every column in the exact block of
each of its filaments, the blocks' corrections summed), against the engine's block SSOR.
Usage: python additive.py DUMP_DIR [SOLVE ...]"""
import sys
import numpy as np
from study import load, block_ssor, pcg


def stars(P):
    """The columns of each filament (a column between two filaments is in both)."""
    of = {}
    for c, (a, b) in enumerate(zip(P["f0"], P["f1"])):
        of.setdefault(a, []).append(c)
        if b != a:
            of.setdefault(b, []).append(c)
    return [np.array(of[f]) for f in sorted(of)]


def additive_schwarz(P):
    S = P["S"].tocsr(); n = S.shape[0]
    blocks = [(s, np.linalg.inv(S[s][:, s].toarray())) for s in stars(P)]
    idx = np.concatenate([s for s, _ in blocks])

    def M(r):
        z = np.zeros(n)
        np.add.at(z, idx, np.concatenate([inv @ r[s] for s, inv in blocks]))
        return z
    return M, np.array([len(s) for s, _ in blocks])


def main():
    d, solves = sys.argv[1], [int(k) for k in sys.argv[2:]] or [0]
    for k in solves:
        P = load(d, k); S = P["S"]
        gid = np.repeat(np.arange(len(P["groups"]) - 1), np.diff(P["groups"]))
        engine, _ = pcg(P, block_ssor(S, gid, P["omega"]))
        M, sizes = additive_schwarz(P)
        schwarz, _ = pcg(P, M)
        print(f"solve {k}: {S.shape[0]} columns, {len(sizes)} stars of {sizes.mean():.1f} columns "
              f"(largest {sizes.max()}); CG iterations: engine {engine}, additive stars {schwarz}")


if __name__ == "__main__":
    main()
