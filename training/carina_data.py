"""Loads Carina synthetic datasets (``carina dataset generate``) with numpy only.

The project has no image library in its virtualenv, so this module carries a small PNG decoder
(8-bit RGB, 8-bit and 16-bit greyscale, non-interlaced: exactly what ``carina-camera`` writes).

Feature definition shared with the Rust side (``crates/carina-perception/src/onnx/preprocess.rs``);
change both together:

* the frame is resized to the model input ``MODEL_W x MODEL_H``: each model pixel averages the
  source pixels of its range (``_ranges``; box average when shrinking, nearest when growing);
* channels: ``r, g, b`` in [0, 1]; ``height = clip((z_world - HEIGHT_REF_M) / HEIGHT_SCALE_M, +-HEIGHT_CLIP)`` where ``z_world``
  is the mean world-frame height (``world_from_camera``) of the unprojected valid points in the
  model pixel (0 where it has none);
  ``valid`` = 1 where the model pixel has any valid depth, else 0.
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from multiprocessing import Pool

import numpy as np

MODEL_W = 612
MODEL_H = 512
HEIGHT_REF_M = -0.01
HEIGHT_SCALE_M = 0.02
HEIGHT_CLIP = 4.0
N_CLASSES = 6  # 0 bg, 1 trachea, 2 tumor, 3 char, 4 gripper, 5 tool


def _unfilter(raw: bytes, width: int, height: int, bpp: int) -> np.ndarray:
    stride = width * bpp
    out = bytearray(stride * height)
    prev = bytearray(stride)
    pos = 0
    for y in range(height):
        ftype = raw[pos]
        row = bytearray(raw[pos + 1 : pos + 1 + stride])
        pos += 1 + stride
        if ftype == 1:
            for i in range(bpp, stride):
                row[i] = (row[i] + row[i - bpp]) & 0xFF
        elif ftype == 2:
            r = (np.frombuffer(row, np.uint8).astype(np.uint16) + np.frombuffer(prev, np.uint8)) & 0xFF
            row = bytearray(r.astype(np.uint8).tobytes())
        elif ftype == 3:
            for i in range(stride):
                a = row[i - bpp] if i >= bpp else 0
                row[i] = (row[i] + ((a + prev[i]) >> 1)) & 0xFF
        elif ftype == 4:
            for i in range(stride):
                if i >= bpp:
                    a = row[i - bpp]
                    c = prev[i - bpp]
                else:
                    a = 0
                    c = 0
                b = prev[i]
                pa = abs(b - c)
                pb = abs(a - c)
                pc = abs(a + b - 2 * c)
                if pa <= pb and pa <= pc:
                    pr = a
                elif pb <= pc:
                    pr = b
                else:
                    pr = c
                row[i] = (row[i] + pr) & 0xFF
        elif ftype != 0:
            raise ValueError(f"bad PNG filter type {ftype} in row {y}")
        out[y * stride : (y + 1) * stride] = row
        prev = row
    return np.frombuffer(bytes(out), np.uint8)


def read_png(path: str) -> np.ndarray:
    """Decodes a PNG to an array: (h, w, 3) uint8, (h, w) uint8 or (h, w) uint16."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, hdr = 8, [], None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
    if hdr is None:
        raise ValueError(f"{path}: no IHDR")
    w, h, depth, ctype, _, _, interlace = hdr
    channels = {0: 1, 2: 3}.get(ctype)
    if channels is None or depth not in (8, 16) or interlace != 0:
        raise ValueError(f"{path}: unsupported PNG (colour type {ctype}, depth {depth})")
    bpp = channels * depth // 8
    px = _unfilter(zlib.decompress(b"".join(idat)), w, h, bpp)
    if depth == 16:
        px = px.view(">u2").astype(np.uint16)
    return px.reshape((h, w, 3) if channels == 3 else (h, w))


def _load_one(args):
    root, img = args
    stem = os.path.splitext(os.path.basename(img["file_name"]))[0]
    color = read_png(os.path.join(root, img["file_name"]))
    depth = read_png(os.path.join(root, img["depth_file"])).astype(np.float32) * 1e-4
    depth[depth == 0] = np.nan
    label = read_png(os.path.join(root, img["label_file"]))
    meta = json.load(open(os.path.join(root, "meta", stem + ".json")))
    return stem, color, depth, label, meta


def load_dataset(root: str, cache_dir: str | None = None, workers: int = 2):
    """Returns a list of dicts (stem, color, depth_m, label, meta), decoded once and cached."""
    coco = json.load(open(os.path.join(root, "coco.json")))
    images = sorted(coco["images"], key=lambda i: i["file_name"])
    cache = None
    if cache_dir is not None:
        os.makedirs(cache_dir, exist_ok=True)
        cache = os.path.join(cache_dir, os.path.abspath(root).strip("/").replace("/", "_") + ".npz")
        if os.path.exists(cache) and os.path.getmtime(cache) >= os.path.getmtime(
            os.path.join(root, "coco.json")
        ):
            with np.load(cache, allow_pickle=False) as z:
                color, depth, label = z["color"], z["depth"], z["label"]
                metas, stems = json.loads(str(z["metas"])), json.loads(str(z["stems"]))
            return [
                dict(stem=s, color=color[i], depth_m=depth[i], label=label[i], meta=metas[i])
                for i, s in enumerate(stems)
            ]
    with Pool(workers) as pool:
        rows = pool.map(_load_one, [(root, i) for i in images])
    frames = [dict(stem=s, color=c, depth_m=d, label=l, meta=m) for s, c, d, l, m in rows]
    if cache is not None:
        np.savez(
            cache,
            color=np.stack([f["color"] for f in frames]),
            depth=np.stack([f["depth_m"] for f in frames]),
            label=np.stack([f["label"] for f in frames]),
            stems=json.dumps([f["stem"] for f in frames]),
            metas=json.dumps([f["meta"] for f in frames]),
        )
    return frames


def world_height(depth_m: np.ndarray, meta: dict) -> np.ndarray:
    """World-frame z (m) of every pixel's point (NaN where depth is missing)."""
    k = meta["intrinsics"]
    m = np.array(meta["world_from_camera"]["matrix_row_major"], dtype=np.float64)
    h, w = depth_m.shape
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    z = depth_m.astype(np.float64)
    x = (u - k["cx_px"]) * z / k["fx_px"]
    y = (v - k["cy_px"]) * z / k["fy_px"]
    return m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3]


def _ranges(src: int, dst: int):
    """Source pixel range [lo, hi) of every model pixel: box average when shrinking,
    nearest-neighbour when growing (``lo = i*src//dst``, ``hi = max((i+1)*src//dst, lo+1)``)."""
    i = np.arange(dst)
    lo = i * src // dst
    hi = np.maximum((i + 1) * src // dst, lo + 1)
    return lo, hi


def _box_sum(img: np.ndarray, ylo, yhi, xlo, xhi) -> np.ndarray:
    s = np.zeros((img.shape[0] + 1, img.shape[1] + 1), dtype=np.float64)
    s[1:, 1:] = img.astype(np.float64).cumsum(0).cumsum(1)
    return s[yhi][:, xhi] - s[ylo][:, xhi] - s[yhi][:, xlo] + s[ylo][:, xlo]


def features(color: np.ndarray, depth_m: np.ndarray, meta: dict) -> np.ndarray:
    """Model input (5, MODEL_H, MODEL_W) float32 for one frame (see module docs)."""
    h, w = depth_m.shape
    ylo, yhi = _ranges(h, MODEL_H)
    xlo, xhi = _ranges(w, MODEL_W)
    count = (yhi - ylo)[:, None] * (xhi - xlo)[None, :]
    out = np.zeros((5, MODEL_H, MODEL_W), dtype=np.float64)
    for c in range(3):
        out[c] = _box_sum(color[..., c], ylo, yhi, xlo, xhi) / (count * 255.0)
    zw = world_height(depth_m, meta)
    ok = np.isfinite(zw)
    vcount = _box_sum(ok, ylo, yhi, xlo, xhi)
    zsum = _box_sum(np.where(ok, zw, 0.0), ylo, yhi, xlo, xhi)
    valid = vcount > 0.5
    mean = np.where(valid, zsum / np.maximum(vcount, 1.0), HEIGHT_REF_M)
    out[3] = np.where(valid, np.clip((mean - HEIGHT_REF_M) / HEIGHT_SCALE_M, -HEIGHT_CLIP, HEIGHT_CLIP), 0.0)
    out[4] = valid
    return out.astype(np.float32)


def model_labels(label: np.ndarray) -> np.ndarray:
    """Label at model resolution: majority class over each model pixel's source range."""
    h, w = label.shape
    if (h, w) == (MODEL_H, MODEL_W):
        return label.astype(np.int64)
    ylo, yhi = _ranges(h, MODEL_H)
    xlo, xhi = _ranges(w, MODEL_W)
    votes = np.stack([_box_sum(label == c, ylo, yhi, xlo, xhi) for c in range(N_CLASSES)])
    return votes.argmax(0).astype(np.int64)


if __name__ == "__main__":
    import sys
    import time

    t = time.time()
    fr = load_dataset(sys.argv[1], cache_dir=sys.argv[2] if len(sys.argv) > 2 else None)
    print(len(fr), "frames in", round(time.time() - t, 1), "s")
    for f in fr[:3]:
        zw = world_height(f["depth_m"], f["meta"])
        for c in range(N_CLASSES):
            sel = (f["label"] == c) & np.isfinite(zw)
            if sel.any():
                col = f["color"][f["label"] == c].mean(0).round()
                print(f["stem"], c, int(sel.sum()), "z mm p5/p50/p95", np.percentile(zw[sel], [5, 50, 95]).round(4) * 1000, "rgb", col)
