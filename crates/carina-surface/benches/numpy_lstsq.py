#!/usr/bin/env python3
"""numpy baseline for the surface fit benchmark (run by `cargo bench -p carina-surface --bench numpy_compare`).

Usage: numpy_lstsq.py CLOUD.npy SPEC.json

CLOUD.npy: float64 array (n, 3) of x y z in metres.
SPEC.json: {"repeats": R, "models": [{"name": "poly55", "exponents": [[i, j], ...]}, ...]}

What a careful researcher would write: centre and scale x, y to [-1, 1] by the bounding box
(the same normalisation as carina-surface), build the design matrix of monomials u^i v^j with
numpy, solve with numpy.linalg.lstsq (LAPACK gelsd). Prints one JSON object per model:
median wall time of design + lstsq and of lstsq alone (seconds, over R repeats) and the
coefficients in the normalized monomial basis.
"""
import json
import sys
import time

import numpy as np


def main():
    pts = np.load(sys.argv[1])
    spec = json.load(open(sys.argv[2]))
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    out = {"numpy": np.__version__, "n_points": int(len(z)), "models": []}
    for m in spec["models"]:
        exps = [tuple(e) for e in m["exponents"]]
        total, solve, coef = [], [], None
        for _ in range(spec["repeats"]):
            t0 = time.perf_counter()
            cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
            sx, sy = 0.5 * (x.max() - x.min()), 0.5 * (y.max() - y.min())
            u, v = (x - cx) / sx, (y - cy) / sy
            a = np.column_stack([u**i * v**j for i, j in exps])
            t1 = time.perf_counter()
            coef, _, _, _ = np.linalg.lstsq(a, z, rcond=None)
            t2 = time.perf_counter()
            total.append(t2 - t0)
            solve.append(t2 - t1)
        out["models"].append({
            "name": m["name"],
            "median_s": float(np.median(total)),
            "lstsq_median_s": float(np.median(solve)),
            "coefficients": [float(c) for c in coef],
        })
    print(json.dumps(out))


if __name__ == "__main__":
    main()
