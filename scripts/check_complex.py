#!/usr/bin/env python3
"""Second solver for railmodes' complex eigenvalue step, on the matrices that
`railmodes solve --export-matrices DIR` wrote.

1. Projected check: scipy/LAPACK eigenvalues of the exported projected pencil
   (M, C, K in modal coordinates, companion form) against railmodes' own
   eigenvalues in the band (complex.json): the same matrices, another solver.
2. Full check (--full N): for railmodes' N most unstable eigenvalues, a direct
   solve of the full reduced non-symmetric system of eq. (25) (n - m DOFs):
   shift-invert Arnoldi near each eigenvalue on the linearisation
   A z = lambda B z, A = [[0, I], [-K, -C]], B = [[I, 0], [0, M]], with a
   sparse LU of P(sigma) = sigma^2 M + sigma C + K. This measures what the
   projection onto the normal modes costs in accuracy.

Prints one line per check and exits non-zero when a tolerance is missed.
"""
import argparse
import json
import math
import sys
import time

import numpy as np
import scipy.io
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg


def load(directory, name):
    return scipy.io.mmread(f"{directory}/{name}")


def zeta(lam):
    return -2.0 * lam.real / abs(lam.imag)


def projected_check(directory, info, rel_tol):
    m, c, k = (np.asarray(load(directory, f"projected_{x}.mtx")) for x in "MCK")
    n = m.shape[0]
    minv_k = np.linalg.solve(m, k)
    minv_c = np.linalg.solve(m, c)
    companion = np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, -minv_c]])
    start = time.perf_counter()
    values = scipy.linalg.eigvals(companion)
    seconds = time.perf_counter() - start
    lo, hi = info["band"]
    tau = 2.0 * math.pi
    ours = [complex(e["real"], e["imag"]) for e in info["eigenvalues"]]
    theirs = [v for v in values if v.imag > 0 and lo <= v.imag / tau <= hi]
    worst = 0.0
    for lam in ours:
        nearest = min(abs(lam - v) for v in values)
        worst = max(worst, nearest / abs(lam))
    ok = worst <= rel_tol and abs(len(theirs) - len(ours)) <= 1
    print(
        f"projected: {len(ours)} railmodes eigenvalues in {lo}-{hi} Hz, scipy finds {len(theirs)}; "
        f"largest relative distance {worst:.2e} (tolerance {rel_tol:.0e}); scipy eigvals {seconds:.1f} s"
    )
    return ok


def full_check(directory, info, count, f_tol, zeta_tol):
    m, c, k = (scipy.sparse.csc_matrix(load(directory, f"reduced_{x}.mtx")) for x in "MCK")
    n = m.shape[0]
    ok = True
    for e in info["eigenvalues"][:count]:
        sigma = complex(e["real"], e["imag"])
        start = time.perf_counter()
        lu = scipy.sparse.linalg.splu((sigma * sigma * m + sigma * c + k).astype(complex).tocsc())
        shifted = (c + sigma * m).astype(complex)

        def apply(z):
            y1, y2 = z[:n], m @ z[n:]
            w1 = lu.solve(-(y2 + shifted @ y1))
            return np.concatenate([w1, y1 + sigma * w1])

        op = scipy.sparse.linalg.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=complex)
        nu = scipy.sparse.linalg.eigs(op, k=3, which="LM", return_eigenvectors=False, tol=1e-12)
        lams = sigma + 1.0 / nu
        lam = min(lams, key=lambda l: abs(l - sigma))
        seconds = time.perf_counter() - start
        f_full, f_proj = lam.imag / (2 * math.pi), e["frequency_hz"]
        df = abs(f_full - f_proj) / f_full
        dz = abs(zeta(lam) - e["damping_ratio"])
        good = df <= f_tol and dz <= zeta_tol
        ok &= good
        print(
            f"full: projected {f_proj:.3f} Hz zeta {e['damping_ratio']:.5f} | full reduced ({n} DOFs) "
            f"{f_full:.3f} Hz zeta {zeta(lam):.5f} | df {100 * df:.3f} % dzeta {dz:.1e} "
            f"{'ok' if good else 'MISSED'} ({seconds:.1f} s)"
        )
    return ok


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--rel-tol", type=float, default=1e-6)
    parser.add_argument("--full", type=int, default=0, help="check this many most unstable eigenvalues on the full system")
    parser.add_argument("--f-tol", type=float, default=0.005)
    parser.add_argument("--zeta-tol", type=float, default=5e-4)
    args = parser.parse_args()
    with open(f"{args.directory}/complex.json") as f:
        info = json.load(f)
    ok = projected_check(args.directory, info, args.rel_tol)
    if args.full:
        ok &= full_check(args.directory, info, args.full, args.f_tol, args.zeta_tol)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
