"""A tiny fully-convolutional per-pixel classifier in numpy (forward, backward, Adam).

Activations are NHWC; a conv weight is stored (k, k, C_in, C_out) and exported to ONNX as
(C_out, C_in, k, k). Every conv is 'same'-padded (pad = dilation * (k - 1) / 2), stride 1.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import as_strided

# (kernel, dilation, out channels) of the hidden layers; the last layer is a 1x1 conv to classes.
ARCH = [(5, 1, 16), (3, 2, 16), (3, 4, 16)]


def im2col(x: np.ndarray, k: int, d: int) -> np.ndarray:
    n, h, w, c = x.shape
    p = d * (k - 1) // 2
    xp = np.pad(x, ((0, 0), (p, p), (p, p), (0, 0)))
    s = xp.strides
    cols = as_strided(xp, (n, h, w, k, k, c), (s[0], s[1], s[2], s[1] * d, s[2] * d, s[3]))
    return np.ascontiguousarray(cols).reshape(n * h * w, k * k * c)


def col2im(dcols: np.ndarray, shape, k: int, d: int) -> np.ndarray:
    n, h, w, c = shape
    p = d * (k - 1) // 2
    dc = dcols.reshape(n, h, w, k, k, c)
    dxp = np.zeros((n, h + 2 * p, w + 2 * p, c), dtype=dcols.dtype)
    for i in range(k):
        for j in range(k):
            dxp[:, i * d : i * d + h, j * d : j * d + w, :] += dc[:, :, :, i, j, :]
    return dxp[:, p : p + h, p : p + w, :]


class Net:
    def __init__(self, c_in: int, n_classes: int, seed: int):
        rng = np.random.default_rng(seed)
        self.layers = []  # (k, d, W, b)
        c = c_in
        for k, d, o in ARCH + [(1, 1, n_classes)]:
            std = np.sqrt(2.0 / (k * k * c))
            self.layers.append([k, d, (rng.standard_normal((k, k, c, o)) * std).astype(np.float32), np.zeros(o, np.float32)])
            c = o
        self.params = [a for l in self.layers for a in (l[2], l[3])]
        self.m = [np.zeros_like(p) for p in self.params]
        self.v = [np.zeros_like(p) for p in self.params]
        self.t = 0

    def forward(self, x: np.ndarray, keep: bool = False):
        """x: (N, H, W, C) -> logits (N, H, W, classes)."""
        cache = []
        for li, (k, d, w, b) in enumerate(self.layers):
            n, h, wd, c = x.shape
            cols = im2col(x, k, d) if k > 1 else x.reshape(-1, c)
            y = cols @ w.reshape(-1, w.shape[-1]) + b
            last = li == len(self.layers) - 1
            if not last:
                y = np.maximum(y, 0.0)
            if keep:
                cache.append((cols, x.shape, y))
            x = y.reshape(n, h, wd, -1)
        return x, cache

    def backward(self, dlogits: np.ndarray, cache):
        grads = []
        dy = dlogits.reshape(-1, dlogits.shape[-1])
        for li in reversed(range(len(self.layers))):
            k, d, w, _ = self.layers[li]
            cols, xshape, y = cache[li]
            if li != len(self.layers) - 1:
                dy = dy * (y > 0)
            wm = w.reshape(-1, w.shape[-1])
            grads.append(((cols.T @ dy).reshape(w.shape), dy.sum(0)))
            if li > 0:
                dcols = dy @ wm.T
                dx = col2im(dcols, xshape, k, d) if k > 1 else dcols.reshape(xshape)
                dy = dx.reshape(-1, xshape[-1])
        grads.reverse()
        return [g for pair in grads for g in pair]

    def adam(self, grads, lr: float, b1=0.9, b2=0.999, eps=1e-8):
        self.t += 1
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            m *= b1
            m += (1 - b1) * g
            v *= b2
            v += (1 - b2) * g * g
            mh = m / (1 - b1**self.t)
            vh = v / (1 - b2**self.t)
            p -= (lr * mh / (np.sqrt(vh) + eps)).astype(np.float32)

    def predict_proba(self, x: np.ndarray, rows: int = 64) -> np.ndarray:
        """Softmax probabilities (H, W, classes) for one image (H, W, C), in row bands."""
        h = x.shape[0]
        halo = sum(d * (k - 1) // 2 for k, d, _ in ARCH)
        out = []
        for y0 in range(0, h, rows):
            a, b = max(0, y0 - halo), min(h, y0 + rows + halo)
            logits, _ = self.forward(x[None, a:b])
            out.append(logits[0, y0 - a : y0 - a + min(rows, h - y0)])
        z = np.concatenate(out, 0)
        z = z - z.max(-1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(-1, keepdims=True)


def weighted_ce(logits: np.ndarray, labels: np.ndarray, class_w: np.ndarray):
    """Class-weighted mean cross-entropy and its gradient w.r.t. the logits."""
    z = logits.reshape(-1, logits.shape[-1])
    z = z - z.max(1, keepdims=True)
    e = np.exp(z)
    p = e / e.sum(1, keepdims=True)
    y = labels.ravel()
    w = class_w[y]
    norm = w.sum()
    loss = float(-(w * np.log(p[np.arange(len(y)), y] + 1e-12)).sum() / norm)
    g = p
    g[np.arange(len(y)), y] -= 1.0
    g *= (w / norm)[:, None]
    return loss, g.reshape(logits.shape).astype(np.float32)
