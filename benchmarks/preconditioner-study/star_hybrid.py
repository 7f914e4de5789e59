"""CG iterations when exact star blocks of the filaments with the most columns are added to
the engine's SSOR (additive: M^-1 = SSOR + theta * sum of the stars' inverses; session 14).
Usage: python star_hybrid.py DUMP_DIR SOLVE [SOLVE ...]"""
import os, sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study import load, pcg, block_ssor


def stars_of(P):
    stars = {}
    for c, (a, b) in enumerate(zip(P["f0"], P["f1"])):
        stars.setdefault(a, []).append(c)
        if b != a:
            stars.setdefault(b, []).append(c)
    return stars


def hybrid(P, gid, omega, fraction, theta):
    S = P["S"].tocsr(); ssor = block_ssor(S, gid, omega); stars = stars_of(P)
    chosen = sorted(stars, key=lambda f: -len(stars[f]))[: int(round(fraction * len(stars)))]
    blocks = [(np.array(stars[f]), np.linalg.inv(S[stars[f]][:, stars[f]].toarray())) for f in chosen]

    def M(r):
        z = ssor(r)
        for s, inv in blocks:
            z[s] += theta * (inv @ r[s])
        return z
    return M, len(chosen)


def main():
    d = sys.argv[1]
    for k in [int(x) for x in sys.argv[2:]]:
        P = load(d, k); om = P["omega"]
        gid = np.repeat(np.arange(len(P["groups"]) - 1), np.diff(P["groups"]))
        print(f"solve {k}: the engine's PCG {pcg(P, block_ssor(P['S'], gid, om))[0]} iterations")
        for fraction in (0.01, 0.03, 0.1, 0.3, 1.0):
            for theta in (0.5, 1.0):
                M, n = hybrid(P, gid, om, fraction, theta)
                print(f"  stars of the top {fraction:.0%} ({n}), theta {theta}: {pcg(P, M)[0]} iterations", flush=True)


if __name__ == "__main__":
    main()
