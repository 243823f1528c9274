"""Trains the two-stage detector (torch, the training environment of `make train-env`).

A Faster R-CNN (torchvision's ``FasterRCNN``) on a MobileNetV3-Large FPN backbone, from scratch
(no pretrained weights can be downloaded here), with a five-channel stem taking the class-map
model's input (``carina_data.features``: r, g, b, height, valid at 612 x 512, so the Rust side
shares one preprocessing) and a slim box head (a 256-wide two-layer MLP instead of 1024) to keep
the file well under 50 MB. Classes: trachea, tumor, char, gripper, tool, each a box around all
the pixels of that class (the trial's truth boxes). Real per-class scores, any number of boxes,
none when nothing is found. Exported to ONNX (input ``input`` [5, 512, 612]; outputs ``boxes``
[N, 4] in model pixels, ``labels`` [N], ``scores`` [N]).

    python detector.py --train DIR --val DIR --test DIR [--test DIR ...] --out models/
"""

from __future__ import annotations

import argparse
import json
import os
import time
from multiprocessing import Pool

import numpy as np
import torch
from torch import nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.backbone_utils import mobilenet_backbone
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead

import carina_data as cd
from segmenter import folder_hash, load_frame

SEED = 23
CLASS_NAMES = ["background", "trachea", "tumor", "char", "gripper", "tool"]
MIN_BOX_PIXELS = 20  # at model resolution: smaller specks are not objects to box


def model_boxes(label_m: np.ndarray):
    """(boxes [K, 4] x0 y0 x1 y1 in model pixels, labels [K]) of the classes present."""
    boxes, labels = [], []
    for c in range(1, cd.N_CLASSES):
        ys, xs = np.nonzero(label_m == c)
        if len(xs) < MIN_BOX_PIXELS:
            continue
        boxes.append([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
        labels.append(c)
    return np.array(boxes, np.float32).reshape(-1, 4), np.array(labels, np.int64)


def _one(args):
    root, img = args
    stem, color, depth, label, meta = load_frame(root, img)
    x = cd.features(color, depth, meta).astype(np.float16)
    boxes, labels = model_boxes(cd.model_labels(label))
    return stem, x, boxes, labels, json.load(open(os.path.join(root, "meta", stem + ".json")))["state"]["cuts"]


def load_set(root: str, workers: int = 2):
    coco = json.load(open(os.path.join(root, "coco.json")))
    images = sorted(coco["images"], key=lambda i: i["file_name"])
    with Pool(workers) as pool:
        return pool.map(_one, [(root, i) for i in images], chunksize=4)


def build(num_classes: int = cd.N_CLASSES) -> FasterRCNN:
    backbone = mobilenet_backbone(backbone_name="mobilenet_v3_large", weights=None, fpn=True, trainable_layers=6)
    stem = backbone.body["0"][0]
    backbone.body["0"][0] = nn.Conv2d(5, stem.out_channels, stem.kernel_size, stem.stride, stem.padding, bias=False)
    anchors = AnchorGenerator(((16, 32, 64, 128, 256, 512),) * 3, ((0.5, 1.0, 2.0),) * 3)
    rep = 256
    return FasterRCNN(
        backbone,
        rpn_anchor_generator=anchors,
        box_head=TwoMLPHead(backbone.out_channels * 7 * 7, rep),
        box_predictor=FastRCNNPredictor(rep, num_classes),
        min_size=cd.MODEL_H,
        max_size=cd.MODEL_W,
        image_mean=[0.5, 0.5, 0.5, 0.0, 0.5],
        image_std=[0.25, 0.25, 0.25, 1.0, 0.5],
        rpn_batch_size_per_image=128,
        box_batch_size_per_image=128,
        box_score_thresh=0.05,
        box_detections_per_img=20,
    )


def augment(x: torch.Tensor, boxes: torch.Tensor, gen: torch.Generator):
    """Flips (with the boxes), colour gain per channel (+-15 %) and colour noise."""
    _, h, w = x.shape
    b = boxes.clone()
    if torch.rand(1, generator=gen) < 0.5:
        x = x.flip(2)
        b[:, [0, 2]] = w - boxes[:, [2, 0]]
    if torch.rand(1, generator=gen) < 0.5:
        x = x.flip(1)
        b2 = b.clone()
        b[:, [1, 3]] = h - b2[:, [3, 1]]
    gain = 1.0 + 0.15 * (2 * torch.rand(3, 1, 1, generator=gen) - 1)
    rgb = (x[:3] * gain + 0.01 * torch.randn(x[:3].shape, generator=gen)).clamp(0, 1)
    return torch.cat([rgb, x[3:]], 0), b


def train(frames, steps: int, batch: int, log_every: int = 20):
    torch.manual_seed(SEED)
    gen = torch.Generator().manual_seed(SEED)
    net = build()
    params = [p for p in net.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=1e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=1e-3, total_steps=steps, pct_start=0.05)
    net.train()
    t0 = time.time()
    usable = [f for f in frames if len(f[3])]
    for step in range(steps):
        idx = torch.randint(0, len(usable), (batch,), generator=gen)
        images, targets = [], []
        for i in idx.tolist():
            _, x, boxes, labels, _ = usable[i]
            xi, bi = augment(torch.from_numpy(x).float(), torch.from_numpy(boxes), gen)
            images.append(xi)
            targets.append({"boxes": bi, "labels": torch.from_numpy(labels)})
        losses = net(images, targets)
        loss = sum(losses.values())
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)
        opt.step()
        sched.step()
        if step % log_every == 0 or step == steps - 1:
            parts = " ".join(f"{k[5:]}={v.item():.3f}" for k, v in losses.items())
            print(f"step {step} loss {loss.item():.3f} ({parts}) {time.time() - t0:.0f} s", flush=True)
    net.eval()
    return net, time.time() - t0


def box_iou(a, b) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def evaluate(net, frames):
    """Per class: IoU of the top-scoring box with the true box (0 when missed), false
    positives (a box of an absent class with score >= 0.5), and the top scores; by cut count."""
    out = {}
    for stem, x, boxes, labels, cuts in frames:
        with torch.no_grad():
            det = net([torch.from_numpy(x).float()])[0]
        row = out.setdefault(cuts, {c: {"iou": [], "score": [], "false_pos": 0, "absent": 0} for c in (1, 2, 4)})
        for c in (1, 2, 4):
            sel = det["labels"] == c
            top = int(torch.argmax(torch.where(sel, det["scores"], -1.0))) if bool(sel.any()) else None
            if c in labels.tolist():
                truth = boxes[labels.tolist().index(c)]
                if top is None:
                    row[c]["iou"].append(0.0)
                else:
                    row[c]["iou"].append(box_iou(det["boxes"][top].tolist(), truth.tolist()))
                    row[c]["score"].append(float(det["scores"][top]))
            else:
                row[c]["absent"] += 1
                if top is not None and float(det["scores"][top]) >= 0.5:
                    row[c]["false_pos"] += 1
    return out


def export_onnx(net, path: str):
    import onnx

    net.eval()
    x = torch.zeros(5, cd.MODEL_H, cd.MODEL_W)
    torch.onnx.export(
        net, ([x],), path, input_names=["input"], output_names=["boxes", "labels", "scores"],
        opset_version=17, dynamo=False,
    )
    net.eval()
    model = onnx.load(path)
    props = {
        "carina.kind": "rcnn_detector",
        "carina.classes": ",".join(CLASS_NAMES),
        "carina.height_ref_m": repr(cd.HEIGHT_REF_M),
        "carina.height_scale_m": repr(cd.HEIGHT_SCALE_M),
        "carina.height_clip": repr(cd.HEIGHT_CLIP),
    }
    for key, val in props.items():
        p = model.metadata_props.add()
        p.key, p.value = key, val
    model.doc_string = "Carina two-stage detector (Faster R-CNN, MobileNetV3-Large FPN, 5-channel input), torch-trained from scratch"
    onnx.checker.check_model(model)
    onnx.save(model, path)


def summarize(res):
    table = {}
    for cuts, row in sorted(res.items()):
        table[str(cuts)] = {
            CLASS_NAMES[c]: {
                "box_iou_mean": round(float(np.mean(v["iou"])), 4) if v["iou"] else None,
                "box_iou_std": round(float(np.std(v["iou"])), 4) if v["iou"] else None,
                "n": len(v["iou"]),
                "top_score_mean": round(float(np.mean(v["score"])), 4) if v["score"] else None,
                "false_positives": v["false_pos"],
                "absent": v["absent"],
            }
            for c, v in row.items()
        }
    merged = {c: {"iou": [], "false_pos": 0} for c in (1, 2, 4)}
    for row in res.values():
        for c, v in row.items():
            merged[c]["iou"] += v["iou"]
            merged[c]["false_pos"] += v["false_pos"]
    table["all"] = {
        CLASS_NAMES[c]: {"box_iou_mean": round(float(np.mean(v["iou"])), 4), "box_iou_std": round(float(np.std(v["iou"])), 4), "n": len(v["iou"]), "false_positives": v["false_pos"]}
        for c, v in merged.items() if v["iou"]
    }
    return table


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train", required=True)
    ap.add_argument("--val", required=True)
    ap.add_argument("--test", action="append", default=[])
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--from-weights", action="store_true")
    ap.add_argument("--cache", default="../target/train_data/cache")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    os.makedirs(args.cache, exist_ok=True)
    weights = os.path.join(args.cache, "detector.pt")
    run_file = os.path.join(args.cache, "detector_run.json")
    if args.from_weights:
        net = build()
        net.load_state_dict(torch.load(weights))
        net.eval()
        run = json.load(open(run_file))
        args.steps, args.batch, train_s = run["steps"], run["batch"], run["train_seconds"]
    else:
        t = time.time()
        frames = load_set(args.train)
        print(f"{len(frames)} training frames in {time.time() - t:.0f} s", flush=True)
        net, train_s = train(frames, args.steps, args.batch)
        train_s = round(train_s, 1)
        del frames
        torch.save(net.state_dict(), weights)
        with open(run_file, "w") as f:
            json.dump({"steps": args.steps, "batch": args.batch, "train_seconds": train_s}, f)
    path = os.path.join(args.out, "carina_rcnn.onnx")
    export_onnx(net, path)
    card = {
        "model": os.path.basename(path), "seed": SEED, "steps": args.steps, "batch": args.batch,
        "parameters": sum(p.numel() for p in net.parameters()), "train_seconds": train_s,
        "torch": torch.__version__,
        "data_sha256": {os.path.basename(os.path.normpath(d)): folder_hash(d) for d in [args.train, args.val, *args.test]},
        "eval": {},
    }
    for root in [args.val, *args.test]:
        name = os.path.basename(os.path.normpath(root))
        card["eval"][name] = summarize(evaluate(net, load_set(root)))
        print(name, json.dumps(card["eval"][name]["all"]), flush=True)
    with open(os.path.join(args.out, "rcnn_card.json"), "w") as f:
        json.dump(card, f, indent=1)


if __name__ == "__main__":
    main()
