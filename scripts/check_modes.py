#!/usr/bin/env python3
"""Second solver for railmodes' normal modes (scipy/ARPACK on the same matrices).

Reads the unconstrained K and M written by `railmodes modes --export-matrices DIR`
and DIR/model.json (fixed DOFs, contact ties), eliminates the constraints with
its own master-slave transformation, solves with scipy's shift-invert `eigsh`,
and compares the lowest frequencies with railmodes' CSV (`--csv`).

    python3 scripts/check_modes.py DIR modes.csv [--count 100] [--rtol 1e-6] [--all]

Exit status 0 when every compared frequency agrees, 1 otherwise. `--all` asks
eigsh for as many modes as railmodes found (all below the cutoff) and prints
its wall time, for the speed comparison.
"""
import argparse
import json
import sys
import time

import numpy as np
import scipy.io
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh


def tied_transformation(ndof, fixed, ties, wheelset_dofs):
    """u = T q: fixed DOFs dropped, one wheelset DOF per tie eliminated."""
    fixed = set(fixed)
    slaves = {}
    for tie in ties:
        cands = [(abs(w), d, w) for d, w in zip(tie["dofs"], tie["weights"])
                 if d < wheelset_dofs and d not in fixed and d not in slaves and w != 0.0]
        _, slave, ws = max(cands)
        slaves[slave] = [(d, -w / ws) for d, w in zip(tie["dofs"], tie["weights"]) if d != slave and d not in fixed]
    free = [d for d in range(ndof) if d not in fixed and d not in slaves]
    col = {d: i for i, d in enumerate(free)}
    rows, cols, vals = [], [], []
    for d in free:
        rows.append(d); cols.append(col[d]); vals.append(1.0)
    for s, expr in slaves.items():
        for d, w in expr:
            rows.append(s); cols.append(col[d]); vals.append(w)
    return sp.csc_matrix((vals, (rows, cols)), shape=(ndof, len(free)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("csv")
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--all", action="store_true")
    args = ap.parse_args()

    with open(f"{args.dir}/model.json") as f:
        model = json.load(f)
    if model.get("couplings"):
        sys.exit("model.json has beam-solid couplings (track.solid_length > 0): this check handles beam rails only")
    k = scipy.io.mmread(f"{args.dir}/K.mtx").tocsc()
    m = scipy.io.mmread(f"{args.dir}/M.mtx").tocsc()
    t = tied_transformation(model["ndof"], model["fixed_dofs"], model["ties"], model["wheelset_dofs"])
    kr = (t.T @ k @ t).tocsc()
    mr = (t.T @ m @ t).tocsc()
    ours = np.loadtxt(args.csv, delimiter=",", skiprows=1, usecols=1, ndmin=1)
    count = len(ours) if args.all else min(args.count, len(ours))
    # Shift below zero: the wheelset's free spin is a zero-frequency mode.
    sigma = -(2 * np.pi * 5.0) ** 2
    start = time.perf_counter()
    w2 = eigsh(kr, k=count, M=mr, sigma=sigma, which="LM", tol=1e-12, return_eigenvectors=False)
    elapsed = time.perf_counter() - start
    theirs = np.sort(np.sqrt(np.maximum(w2, 0.0))) / (2 * np.pi)
    bad = 0
    for i in range(count):
        a, b = ours[i], theirs[i]
        # A zero-frequency mode is compared in absolute terms (1 mHz).
        ok = abs(a - b) <= 1e-3 if b < 1.0 else abs(a - b) <= args.rtol * b
        if not ok:
            bad += 1
            print(f"mode {i + 1}: railmodes {a:.9f} Hz, scipy {b:.9f} Hz")
    worst = max((abs(ours[i] - theirs[i]) / theirs[i] for i in range(count) if theirs[i] >= 1.0), default=0.0)
    print(f"scipy eigsh: {count} modes of {kr.shape[0]} reduced DOFs in {elapsed:.2f} s; "
          f"largest relative difference {worst:.2e}; {bad} outside rtol {args.rtol:g}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
