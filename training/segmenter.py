"""Trains the box-prompted segmenter (torch, the training environment of `make train-env`).

Input: the crop around a prompt box (``prompt_crop.py``: r, g, b, height, valid, box; 96 x 96).
Output: per prompt class (trachea, tumor, gripper) the mask probability over the crop and a predicted IoU
of that mask (the quality score the supervisor is shown). Trained with jittered prompt boxes
(scale 0.8-1.3 per axis, shift +-15 % of the box), so that a loose or shifted box still gives the
object's whole mask, including the parts outside the box. Exported to ONNX (`export_onnx`).

    python segmenter.py --train DIR --val DIR --test DIR [--test DIR ...] --out models/
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from multiprocessing import Pool

import numpy as np
import torch
from PIL import Image
from torch import nn

import carina_data as cd
import prompt_crop as pc

SEED = 17
CLASS_NAMES = {1: "trachea", 2: "tumor", 4: "gripper"}


def load_frame(root: str, img: dict):
    stem = os.path.splitext(os.path.basename(img["file_name"]))[0]
    color = np.asarray(Image.open(os.path.join(root, img["file_name"])).convert("RGB"))
    depth = np.asarray(Image.open(os.path.join(root, img["depth_file"]))).astype(np.float32) * 1e-4
    depth[depth == 0] = np.nan
    label = np.asarray(Image.open(os.path.join(root, img["label_file"])))
    meta = json.load(open(os.path.join(root, "meta", stem + ".json")))
    return stem, color, depth, label, meta


def _frame_samples(args):
    """Crops of one frame: per present prompt class, one tight box and `jitters` jittered ones."""
    root, img, jitters, seed = args
    stem, color, depth, label, meta = load_frame(root, img)
    pre = pc.FramePrefix(color, depth, meta, label)
    rng = np.random.default_rng(seed)
    xs, ys, cls = [], [], []
    for k, c in enumerate(pc.PROMPT_CLASSES):
        box = pc.tight_box(label == c)
        if box is None:
            continue
        boxes = [box] + [pc.jitter_box(box, rng) for _ in range(jitters)]
        for b in boxes:
            xs.append(pre.features(b).astype(np.float16))
            ys.append(pre.target(b)[k].astype(np.float16))
            cls.append(k)
    return xs, ys, cls


def crop_set(root: str, jitters: int, seed: int, workers: int = 2):
    coco = json.load(open(os.path.join(root, "coco.json")))
    images = sorted(coco["images"], key=lambda i: i["file_name"])
    jobs = [(root, img, jitters, seed * 100003 + n) for n, img in enumerate(images)]
    with Pool(workers) as pool:
        parts = pool.map(_frame_samples, jobs, chunksize=4)
    xs = np.stack([x for p in parts for x in p[0]])
    ys = np.stack([y for p in parts for y in p[1]])
    cls = np.array([c for p in parts for c in p[2]], dtype=np.int64)
    return xs, ys, cls


def block(cin, cout):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
    )


class PromptSegmenter(nn.Module):
    """A small U-Net over the crop; one mask and one IoU output per prompt class."""

    def __init__(self, widths=(16, 32, 48, 64)):
        super().__init__()
        w1, w2, w3, w4 = widths
        n = len(pc.PROMPT_CLASSES)
        self.e1, self.e2, self.e3, self.e4 = block(pc.N_CHANNELS, w1), block(w1, w2), block(w2, w3), block(w3, w4)
        self.pool = nn.MaxPool2d(2)
        self.up = nn.Upsample(scale_factor=2, mode="bilinear", align_corners=False)
        self.d3, self.d2, self.d1 = block(w4 + w3, w3), block(w3 + w2, w2), block(w2 + w1, w1)
        self.mask = nn.Conv2d(w1, n, 1)
        self.iou = nn.Sequential(nn.Linear(w4 + 2 * n, 64), nn.ReLU(inplace=True), nn.Linear(64, n))

    def forward(self, x):
        e1 = self.e1(x)
        e2 = self.e2(self.pool(e1))
        e3 = self.e3(self.pool(e2))
        e4 = self.e4(self.pool(e3))
        d3 = self.d3(torch.cat([self.up(e4), e3], 1))
        d2 = self.d2(torch.cat([self.up(d3), e2], 1))
        d1 = self.d1(torch.cat([self.up(d2), e1], 1))
        logits = self.mask(d1)
        prob = torch.sigmoid(logits)
        # The quality head sees the bottleneck and how confident and how large each mask is.
        stats = torch.cat([(prob * (1 - prob)).mean((2, 3)), prob.mean((2, 3))], 1)
        iou = torch.sigmoid(self.iou(torch.cat([e4.mean((2, 3)), stats.detach()], 1)))
        return logits, prob, iou


def augment(x: torch.Tensor, y: torch.Tensor, gen: torch.Generator):
    """Rotations by 90 degrees and flips (crop and target together), colour gain per channel
    (white balance and lighting +-15 %), and sensor noise on the colour."""
    k = int(torch.randint(0, 4, (1,), generator=gen))
    x, y = torch.rot90(x, k, (2, 3)), torch.rot90(y, k, (1, 2))
    if torch.rand(1, generator=gen) < 0.5:
        x, y = x.flip(3), y.flip(2)
    b = x.shape[0]
    gain = 1.0 + 0.15 * (2 * torch.rand(b, 3, 1, 1, generator=gen) - 1)
    rgb = x[:, :3] * gain + 0.01 * torch.randn(x[:, :3].shape, generator=gen)
    return torch.cat([rgb.clamp(0, 1), x[:, 3:]], 1), y


def predicted_masks_iou(prob: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    p, t = prob > 0.5, target > 0.5
    inter = (p & t).sum((1, 2)).float()
    union = (p | t).sum((1, 2)).float()
    return torch.where(union > 0, inter / union.clamp(min=1), torch.ones_like(union))


def train(x, y, cls, steps: int, batch: int, log_every: int = 100):
    torch.manual_seed(SEED)
    gen = torch.Generator().manual_seed(SEED)
    net = PromptSegmenter()
    opt = torch.optim.AdamW(net.parameters(), lr=2e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=2e-3, total_steps=steps, pct_start=0.1)
    bce = nn.BCEWithLogitsLoss()
    n = len(x)
    t0 = time.time()
    net.train()
    for step in range(steps):
        idx = torch.randint(0, n, (batch,), generator=gen)
        xb = torch.from_numpy(x[idx.numpy()]).float()
        yb = torch.from_numpy(y[idx.numpy()]).float()
        cb = torch.from_numpy(cls[idx.numpy()])
        xb, yb = augment(xb, yb, gen)
        logits, prob, iou = net(xb)
        sel = torch.arange(batch)
        lg, pr, q = logits[sel, cb], prob[sel, cb], iou[sel, cb]
        inter = (pr * yb).sum((1, 2))
        dice = 1 - (2 * inter + 1) / (pr.sum((1, 2)) + yb.sum((1, 2)) + 1)
        true_iou = predicted_masks_iou(pr.detach(), yb)
        loss = bce(lg, yb) + dice.mean() + ((q - true_iou) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % log_every == 0 or step == steps - 1:
            print(f"step {step} loss {loss.item():.4f} crop IoU {true_iou.mean().item():.3f} "
                  f"({time.time() - t0:.0f} s)", flush=True)
    net.eval()
    return net, time.time() - t0


def evaluate(net, root: str, jitters=((1.0, 1.0, 0.0, 0.0),)):
    """Frame-resolution mask IoU per class for prompts = the tight true box transformed by each
    (scale_x, scale_y, shift_x, shift_y) of `jitters`."""
    coco = json.load(open(os.path.join(root, "coco.json")))
    out = {j: {c: [] for c in pc.PROMPT_CLASSES} for j in jitters}
    for img in sorted(coco["images"], key=lambda i: i["file_name"]):
        stem, color, depth, label, meta = load_frame(root, img)
        pre = pc.FramePrefix(color, depth, meta)
        h, w = label.shape
        for k, c in enumerate(pc.PROMPT_CLASSES):
            truth = label == c
            box = pc.tight_box(truth)
            if box is None:
                continue
            for j in jitters:
                sx, sy, dx, dy = j
                x0, y0, x1, y1 = box
                cx, cy = 0.5 * (x0 + x1) + dx * (x1 - x0), 0.5 * (y0 + y1) + dy * (y1 - y0)
                bw, bh = sx * (x1 - x0), sy * (y1 - y0)
                b = (cx - 0.5 * bw, cy - 0.5 * bh, cx + 0.5 * bw, cy + 0.5 * bh)
                with torch.no_grad():
                    _, prob, _ = net(torch.from_numpy(pre.features(b)[None]))
                m = pc.frame_mask(prob[0, k].numpy(), b, w, h)
                inter, union = (m & truth).sum(), (m | truth).sum()
                out[j][c].append(float(inter / union) if union else 1.0)
    return out


class Exported(nn.Module):
    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, crop):
        _, prob, iou = self.net(crop)
        return prob, iou


def export_onnx(net, path: str):
    import onnx

    s = pc.CROP_SIZE
    torch.onnx.export(
        Exported(net).eval(), (torch.zeros(1, pc.N_CHANNELS, s, s),), path, input_names=["crop"],
        output_names=["mask_prob", "iou"], opset_version=17, dynamo=False,
    )
    net.eval()
    model = onnx.load(path)
    props = {
        "carina.kind": "prompt_segmenter",
        "carina.classes": ",".join(CLASS_NAMES[c] for c in pc.PROMPT_CLASSES),
        "carina.crop_size": str(s),
        "carina.crop_context": repr(pc.CROP_CONTEXT),
        "carina.min_box_px": repr(pc.MIN_BOX_PX),
        "carina.height_ref_m": repr(cd.HEIGHT_REF_M),
        "carina.height_scale_m": repr(cd.HEIGHT_SCALE_M),
        "carina.height_clip": repr(cd.HEIGHT_CLIP),
    }
    for key, val in props.items():
        p = model.metadata_props.add()
        p.key, p.value = key, val
    model.doc_string = "Carina box-prompted segmenter (crop + box -> mask, predicted IoU), torch-trained"
    onnx.checker.check_model(model)
    onnx.save(model, path)


def folder_hash(root: str) -> str:
    h = hashlib.sha256()
    for dirpath, _, files in sorted(os.walk(root)):
        for f in sorted(files):
            p = os.path.join(dirpath, f)
            h.update(os.path.relpath(p, root).encode())
            h.update(open(p, "rb").read())
    return h.hexdigest()


def summary_stats(values):
    a = np.array(values)
    return {"mean": round(float(a.mean()), 4), "std": round(float(a.std()), 4), "min": round(float(a.min()), 4), "n": len(a)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--test", action="append", default=[])
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=24)
    ap.add_argument("--jitters", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--from-weights", action="store_true", help="export and evaluate the weights of the last run")
    ap.add_argument("--cache", default="../target/train_data/cache", help="where the trained weights are kept")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    weights = os.path.join(args.cache, "prompt_seg.pt")
    run_file = os.path.join(args.cache, "prompt_seg_run.json")
    if args.from_weights:
        net = PromptSegmenter()
        net.load_state_dict(torch.load(weights))
        net.eval()
        run = json.load(open(run_file))
        args.steps, args.batch, args.jitters, train_s = run["steps"], run["batch"], run["jitters"], run["train_seconds"]
    else:
        t = time.time()
        x, y, cls = crop_set(args.train, args.jitters, SEED)
        print(f"{len(x)} training crops from {args.train} in {time.time() - t:.0f} s", flush=True)
        net, train_s = train(x, y, cls, args.steps, args.batch)
        train_s = round(train_s, 1)
        del x, y
        os.makedirs(args.cache, exist_ok=True)
        torch.save(net.state_dict(), weights)
        with open(run_file, "w") as f:
            json.dump({"steps": args.steps, "batch": args.batch, "jitters": args.jitters, "train_seconds": round(train_s, 1)}, f)
    path = os.path.join(args.out, "carina_prompt_seg.onnx")
    export_onnx(net, path)
    jit = ((1.0, 1.0, 0.0, 0.0), (1.3, 1.3, 0.0, 0.0), (1.0, 1.0, 0.1, 0.0), (1.0, 1.0, 0.0, 0.1), (0.85, 0.85, 0.0, 0.0))
    card = {
        "model": os.path.basename(path),
        "seed": SEED, "steps": args.steps, "batch": args.batch, "jitters_per_box": args.jitters,
        "crop_size": pc.CROP_SIZE, "crop_context": pc.CROP_CONTEXT,
        "parameters": sum(p.numel() for p in net.parameters()),
        "train_seconds": train_s, "torch": torch.__version__,
        "data_sha256": {os.path.basename(os.path.normpath(d)): folder_hash(d) for d in [args.train, args.val, *args.test]},
        "eval": {},
    }
    for root in [args.val, *args.test]:
        res = evaluate(net, root, jit)
        name = os.path.basename(os.path.normpath(root))
        card["eval"][name] = {
            f"scale{j[0]}x{j[1]}_shift{j[2]},{j[3]}": {CLASS_NAMES[c]: summary_stats(v) for c, v in r.items() if v}
            for j, r in res.items()
        }
        print(name, json.dumps(card["eval"][name]), flush=True)
    with open(os.path.join(args.out, "prompt_seg_card.json"), "w") as f:
        json.dump(card, f, indent=1)


if __name__ == "__main__":
    main()
