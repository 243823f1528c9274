"""Trains the Carina per-pixel segmentation CNN with numpy and exports it (and the colour
baseline) to ONNX.

    .venv/bin/python training/train.py --train target/train_data/train_s11 \
        --val target/train_data/val_s12 --test datasets/synthetic_small --out models

Deterministic for fixed data and --seed (numpy RNG, fixed step count). See models/README.md.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time

import numpy as np

import carina_data as cd
from cnn import ARCH, Net, weighted_ce
from export import export_baseline, export_cnn

ROI = 288  # training features are kept for a ROI x ROI window around the labelled tissue
CROP = 96


def roi_window(label: np.ndarray):
    ys, xs = np.nonzero(label)
    h, w = label.shape
    cy = (ys.min() + ys.max()) // 2 if len(ys) else h // 2
    cx = (xs.min() + xs.max()) // 2 if len(xs) else w // 2
    y0 = int(np.clip(cy - ROI // 2, 0, h - ROI))
    x0 = int(np.clip(cx - ROI // 2, 0, w - ROI))
    return y0, x0


def prepare(frames):
    feats, labs = [], []
    for f in frames:
        x = cd.features(f["color"], f["depth_m"], f["meta"]).transpose(1, 2, 0)
        y = cd.model_labels(f["label"]).astype(np.uint8)
        y0, x0 = roi_window(y)
        feats.append(x[y0 : y0 + ROI, x0 : x0 + ROI])
        labs.append(y[y0 : y0 + ROI, x0 : x0 + ROI])
    return np.stack(feats), np.stack(labs)


def batch(rng, feats, labs, size):
    xs, ys = [], []
    for _ in range(size):
        i = rng.integers(len(feats))
        y0, x0 = rng.integers(0, ROI - CROP + 1, size=2)
        x = feats[i, y0 : y0 + CROP, x0 : x0 + CROP]
        y = labs[i, y0 : y0 + CROP, x0 : x0 + CROP]
        r = rng.integers(4)
        x, y = np.rot90(x, r), np.rot90(y, r)
        if rng.integers(2):
            x, y = x[:, ::-1], y[:, ::-1]
        xs.append(x)
        ys.append(y)
    return np.ascontiguousarray(np.stack(xs)), np.stack(ys).astype(np.int64)


def iou(a: np.ndarray, b: np.ndarray):
    u = np.logical_or(a, b).sum()
    return None if u == 0 else float(np.logical_and(a, b).sum() / u)


def unprompted_iou(pred_maps, frames):
    """Mean per-class IoU of argmax maps vs labels over frames where the class is present."""
    res = {}
    for c, name in [(1, "trachea"), (2, "tumor")]:
        vals = [iou(p == c, f["label"] == c) for p, f in zip(pred_maps, frames)]
        vals = [v for v in vals if v is not None]
        res[name] = float(np.mean(vals)) if vals else None
    return res


def dataset_sha256(root: str) -> str:
    """SHA-256 over a dataset folder: every file's relative path and bytes, in sorted order."""
    h = hashlib.sha256()
    files = sorted(
        os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs
    )
    for rel in files:
        h.update(rel.encode() + b"\0")
        with open(os.path.join(root, rel), "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--test", required=True)
    ap.add_argument("--out", default="models")
    ap.add_argument("--cache", default="target/train_data/cache")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=3e-3)
    args = ap.parse_args()

    t0 = time.time()
    train = cd.load_dataset(args.train, args.cache)
    val = cd.load_dataset(args.val, args.cache)
    feats, labs = prepare(train)
    print(f"loaded {len(train)} train / {len(val)} val frames in {time.time() - t0:.1f} s")

    freq = np.bincount(labs.ravel(), minlength=cd.N_CLASSES).astype(np.float64)
    freq /= freq.sum()
    class_w = np.where(freq > 0, freq, 1.0) ** -0.5
    class_w /= (class_w * freq).sum()
    print("class freq (ROI)", freq.round(5), "weights", class_w.round(3))

    # Colour baseline: nearest class-mean RGB over all training pixels (no depth, no context).
    means = np.zeros((cd.N_CLASSES, 3))
    for c in range(cd.N_CLASSES):
        sel = np.concatenate([f["color"][f["label"] == c] for f in train])
        means[c] = sel.mean(0) / 255.0 if len(sel) else 10.0  # absent class: unreachable mean
    print("baseline class-mean RGB", (means * 255).round(1).tolist())

    rng = np.random.default_rng(args.seed)
    net = Net(5, cd.N_CLASSES, args.seed)
    t1 = time.time()
    for step in range(args.steps):
        lr = 1e-4 + 0.5 * (args.lr - 1e-4) * (1 + np.cos(np.pi * step / args.steps))
        x, y = batch(rng, feats, labs, args.batch)
        logits, cache = net.forward(x, keep=True)
        loss, g = weighted_ce(logits, y, class_w.astype(np.float32))
        net.adam(net.backward(g, cache), lr)
        if step % 100 == 0 or step == args.steps - 1:
            print(f"step {step:5d} loss {loss:.4f} lr {lr:.5f} {time.time() - t1:.0f} s", flush=True)
    train_s = time.time() - t1
    print(f"trained {args.steps} steps in {train_s:.1f} s")

    # Per-class logit offsets chosen on the validation set (never the test set).
    vprob = [net.predict_proba(cd.features(f["color"], f["depth_m"], f["meta"]).transpose(1, 2, 0)) for f in val]
    vlog = [np.log(p + 1e-9) for p in vprob]
    bias = np.zeros(cd.N_CLASSES, np.float32)
    for c in (1, 2):
        best = (-1.0, 0.0)
        for off in np.arange(-2.0, 2.01, 0.25):
            b = bias.copy()
            b[c] = off
            s = unprompted_iou([(l + b).argmax(-1) for l in vlog], val)["trachea" if c == 1 else "tumor"]
            if s is not None and s > best[0] + 1e-6:
                best = (s, off)
        bias[c] = best[1]
    net.layers[-1][3] += bias
    print("validation logit offsets", bias.tolist())
    print("validation unprompted IoU", unprompted_iou([(l + bias).argmax(-1) for l in vlog], val))

    os.makedirs(args.out, exist_ok=True)
    cnn_path = os.path.join(args.out, "carina_seg_cnn.onnx")
    base_path = os.path.join(args.out, "baseline_color.onnx")
    export_cnn(net, cnn_path)
    export_baseline(means, base_path)

    # Check the exported graph against numpy, then score both models on the test set.
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    test = cd.load_dataset(args.test, args.cache)
    summary = dict(
        arch=[list(a) for a in ARCH], steps=args.steps, batch=args.batch, crop=CROP, seed=args.seed,
        train_frames=len(train), val_frames=len(val), train_seconds=round(train_s, 1),
        class_weights=class_w.round(4).tolist(), logit_offsets=bias.tolist(),
        train_data_sha256=dataset_sha256(args.train), val_data_sha256=dataset_sha256(args.val),
        test_data_sha256=dataset_sha256(args.test),
    )
    for name, path in [("cnn", cnn_path), ("baseline", base_path)]:
        sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
        maps, dt = [], []
        for i, f in enumerate(test):
            x = cd.features(f["color"], f["depth_m"], f["meta"])[None]
            t = time.time()
            p = sess.run(None, {"input": x})[0][0]
            dt.append(time.time() - t)
            if name == "cnn" and i == 0:
                ref = net.predict_proba(x[0].transpose(1, 2, 0))
                diff = float(np.abs(ref.transpose(2, 0, 1) - p).max())
                print("onnx vs numpy max |dp|", diff)
                assert diff < 1e-3, diff
            maps.append(p.argmax(0))
        summary[name] = dict(unprompted_test_iou=unprompted_iou(maps, test), ort_ms_per_frame=round(1000 * float(np.median(dt)), 1))
        print(name, summary[name])
    with open(os.path.join(args.out, "training_summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    print(f"total {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main()
