#!/usr/bin/env python3
"""Optional cross-check of Carina's UR kinematics against the PyPI `ur-analytic-ik` package (MIT).

Not run by `cargo test`. Usage (scratch venv):
    python3 -m venv /tmp/urik && /tmp/urik/bin/pip install ur-analytic-ik numpy
    cargo run -p carina-kinematics --example ik_dump -- ur10e 2000 > /tmp/ur10e.txt
    /tmp/urik/bin/python crates/carina-kinematics/tests/oracle_ur_analytic_ik.py ur10e /tmp/ur10e.txt

Checks, per sample: the oracle's FK(q) equals Carina's FK (max matrix-entry difference), and the
two IK solution sets are the same set modulo 2π (count and max joint difference after matching).
Exits non-zero if FK differs by more than 1e-9 or a solution has no partner within 1e-6 rad.
"""
import sys

import numpy as np
import ur_analytic_ik


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def main():
    model, path = sys.argv[1], sys.argv[2]
    robot = getattr(ur_analytic_ik, model)
    fk_worst = 0.0
    sol_worst = 0.0
    count_mismatch = 0
    oracle_pose_worst = 0.0
    n = 0
    for line in open(path):
        v = line.split()
        q = np.array([float(x) for x in v[:6]])
        t = np.array([float(x) for x in v[6:22]]).reshape(4, 4)
        k = int(v[22])
        ours = np.array([float(x) for x in v[23:23 + 6 * k]]).reshape(k, 6)
        t_oracle = robot.forward_kinematics(*q)
        fk_worst = max(fk_worst, np.abs(t_oracle - t).max())
        theirs = [np.asarray(s) for s in robot.inverse_kinematics(np.ascontiguousarray(t))]
        theirs = [s for s in theirs if np.all(np.isfinite(s))]
        # Deduplicate the oracle's set the way Carina does (1e-9 rad).
        uniq = []
        for s in theirs:
            if not any(np.abs(wrap(s - u)).max() < 1e-9 for u in uniq):
                uniq.append(s)
        for s in uniq:
            oracle_pose_worst = max(oracle_pose_worst, np.abs(robot.forward_kinematics(*s) - t).max())
        if len(uniq) != k:
            count_mismatch += 1
        for s in uniq:
            d = min(np.abs(wrap(s - o)).max() for o in ours) if k else np.inf
            sol_worst = max(sol_worst, d)
        for o in ours:
            d = min(np.abs(wrap(o - s)).max() for s in uniq) if uniq else np.inf
            sol_worst = max(sol_worst, d)
        n += 1
    print(f"{model}: {n} samples; FK max |ΔT| = {fk_worst:.3e}; IK solution sets: max joint difference "
          f"after matching = {sol_worst:.3e} rad, count mismatches = {count_mismatch}; "
          f"oracle's own FK(IK) error = {oracle_pose_worst:.3e}")
    ok = fk_worst < 1e-9 and sol_worst < 1e-6
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
