"""The box-prompted segmenter's crop, numpy only (shared by training and evaluation).

Definition shared with the Rust side (``crates/carina-perception/src/onnx/crop.rs``); change
both together:

* **crop rectangle** of a prompt box ``(min_x, min_y, max_x, max_y)`` (frame pixels): centre
  ``c`` = the box centre, size = ``CROP_CONTEXT`` x the box size (each side at least
  ``MIN_BOX_PX``), rounded outwards to whole pixels: ``x0 = floor(cx - sx / 2)``,
  ``x1 = max(ceil(cx + sx / 2), x0 + 1)``; the rectangle may leave the frame;
* **resampling** to ``CROP_SIZE x CROP_SIZE``: crop pixel ``i`` covers source columns
  ``[x0 + i*cw // S, max(x0 + (i+1)*cw // S, lo + 1))`` (box average when shrinking, nearest
  when growing), and only the columns inside the frame count;
* **channels** (6): ``r, g, b`` in [0, 1] (mean over the in-frame pixels, 0 where none),
  ``height`` and ``valid`` exactly as the class-map model's (``carina_data.features``), and
  ``box`` = 1 where the crop pixel's centre lies inside the prompt box;
* **back to the frame**: a frame pixel ``(u, v)`` inside the crop rectangle takes the crop's
  probability bilinearly interpolated at ``gx = (u + 0.5 - x0) * S / cw - 0.5`` (likewise ``gy``),
  clamped to the crop's edge pixels; it is in the mask when that probability is > 0.5. Pixels
  outside the rectangle are not.
"""

from __future__ import annotations

import math

import numpy as np

from carina_data import HEIGHT_CLIP, HEIGHT_REF_M, HEIGHT_SCALE_M, world_height

CROP_SIZE = 64
CROP_CONTEXT = 1.6
MIN_BOX_PX = 4.0
N_CHANNELS = 6
# Classes the segmenter is prompted for, in output-channel order (label ids of the dataset).
PROMPT_CLASSES = (1, 2, 4)  # trachea, tumor, gripper


def crop_rect(box, frame_w: int, frame_h: int):
    """Integer crop rectangle (x0, y0, x1, y1) of a prompt box (see module docs)."""
    min_x, min_y, max_x, max_y = (float(b) for b in box)
    cx, cy = 0.5 * (min_x + max_x), 0.5 * (min_y + max_y)
    sx = CROP_CONTEXT * max(max_x - min_x, MIN_BOX_PX)
    sy = CROP_CONTEXT * max(max_y - min_y, MIN_BOX_PX)
    x0 = math.floor(cx - 0.5 * sx)
    y0 = math.floor(cy - 0.5 * sy)
    x1 = max(math.ceil(cx + 0.5 * sx), x0 + 1)
    y1 = max(math.ceil(cy + 0.5 * sy), y0 + 1)
    return x0, y0, x1, y1


def _ranges(lo0: int, n: int, size: int):
    """Source range [lo, hi) (frame coordinates, unclamped) of every crop index."""
    i = np.arange(size)
    lo = lo0 + i * n // size
    hi = np.maximum(lo0 + (i + 1) * n // size, lo + 1)
    return lo, hi


class FramePrefix:
    """Summed-area tables of one frame, so that any crop is a few index operations."""

    def __init__(self, color: np.ndarray, depth_m: np.ndarray, meta: dict, label: np.ndarray | None = None):
        self.h, self.w = depth_m.shape
        zw = world_height(depth_m, meta)
        ok = np.isfinite(zw)
        planes = [color[..., c].astype(np.float64) for c in range(3)]
        planes += [ok.astype(np.float64), np.where(ok, zw, 0.0)]
        if label is not None:
            planes += [(label == c).astype(np.float64) for c in PROMPT_CLASSES]
        self.sat = np.zeros((len(planes), self.h + 1, self.w + 1), dtype=np.float64)
        for k, p in enumerate(planes):
            self.sat[k, 1:, 1:] = p.cumsum(0).cumsum(1)

    def _sums(self, rect, size):
        x0, y0, x1, y1 = rect
        xlo, xhi = _ranges(x0, x1 - x0, size)
        ylo, yhi = _ranges(y0, y1 - y0, size)
        xlo, xhi = np.clip(xlo, 0, self.w), np.clip(xhi, 0, self.w)
        ylo, yhi = np.clip(ylo, 0, self.h), np.clip(yhi, 0, self.h)
        s = self.sat
        sums = s[:, yhi][:, :, xhi] - s[:, ylo][:, :, xhi] - s[:, yhi][:, :, xlo] + s[:, ylo][:, :, xlo]
        count = (yhi - ylo)[:, None] * (xhi - xlo)[None, :]
        return sums, count.astype(np.float64)

    def features(self, box, size: int = CROP_SIZE) -> np.ndarray:
        """(6, size, size) float32 crop input for a prompt box."""
        rect = crop_rect(box, self.w, self.h)
        sums, count = self._sums(rect, size)
        out = np.zeros((N_CHANNELS, size, size), dtype=np.float64)
        inside = count > 0
        for c in range(3):
            out[c] = np.where(inside, sums[c] / (np.maximum(count, 1.0) * 255.0), 0.0)
        vcount, zsum = sums[3], sums[4]
        valid = vcount > 0.5
        mean = np.where(valid, zsum / np.maximum(vcount, 1.0), HEIGHT_REF_M)
        out[3] = np.where(valid, np.clip((mean - HEIGHT_REF_M) / HEIGHT_SCALE_M, -HEIGHT_CLIP, HEIGHT_CLIP), 0.0)
        out[4] = valid
        x0, y0, x1, y1 = rect
        i = np.arange(size) + 0.5
        gx = x0 + i * (x1 - x0) / size
        gy = y0 + i * (y1 - y0) / size
        min_x, min_y, max_x, max_y = (float(b) for b in box)
        out[5] = ((gy >= min_y) & (gy < max_y))[:, None] & ((gx >= min_x) & (gx < max_x))[None, :]
        return out.astype(np.float32)

    def target(self, box, size: int = CROP_SIZE) -> np.ndarray:
        """(len(PROMPT_CLASSES), size, size) float32: share of each crop pixel's in-frame
        source pixels carrying each prompt class (needs the label)."""
        rect = crop_rect(box, self.w, self.h)
        sums, count = self._sums(rect, size)
        return (sums[5:] / np.maximum(count, 1.0)).astype(np.float32)


def frame_mask(prob: np.ndarray, box, frame_w: int, frame_h: int) -> np.ndarray:
    """Frame-resolution boolean mask of one class from its (size, size) crop probability."""
    size = prob.shape[0]
    x0, y0, x1, y1 = crop_rect(box, frame_w, frame_h)
    mask = np.zeros((frame_h, frame_w), dtype=bool)
    u0, u1 = max(x0, 0), min(x1, frame_w)
    v0, v1 = max(y0, 0), min(y1, frame_h)
    if u0 >= u1 or v0 >= v1:
        return mask

    def axis(a0, a1, lo, n):
        g = (np.arange(a0, a1, dtype=np.float64) + 0.5 - lo) * size / n - 0.5
        g = np.clip(g, 0.0, size - 1.0)
        i0 = np.minimum(np.floor(g).astype(np.int64), size - 2) if size > 1 else np.zeros(len(g), np.int64)
        t = g - i0
        return i0, t

    ix, tx = axis(u0, u1, x0, x1 - x0)
    iy, ty = axis(v0, v1, y0, y1 - y0)
    p = prob.astype(np.float64)
    top = p[iy][:, ix] * (1 - tx)[None, :] + p[iy][:, ix + 1] * tx[None, :]
    bot = p[iy + 1][:, ix] * (1 - tx)[None, :] + p[iy + 1][:, ix + 1] * tx[None, :]
    val = top * (1 - ty)[:, None] + bot * ty[:, None]
    mask[v0:v1, u0:u1] = val > 0.5
    return mask


def tight_box(mask: np.ndarray):
    """(min_x, min_y, max_x, max_y) of a boolean mask's pixels (max exclusive), or None."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)


def jitter_box(box, rng: np.random.Generator, scale=(0.8, 1.3), shift=0.15):
    """The box scaled per axis by U(scale) and shifted by U(±shift) of its size, about its centre."""
    min_x, min_y, max_x, max_y = box
    cx, cy = 0.5 * (min_x + max_x), 0.5 * (min_y + max_y)
    w, h = max_x - min_x, max_y - min_y
    sx, sy = rng.uniform(*scale, size=2)
    dx, dy = rng.uniform(-shift, shift, size=2)
    cx, cy = cx + dx * w, cy + dy * h
    w, h = w * sx, h * sy
    return cx - 0.5 * w, cy - 0.5 * h, cx + 0.5 * w, cy + 0.5 * h
