#!/usr/bin/env python3
"""Checks that a screenshot of the rerun web viewer shows a Carina recording, not an empty or
still-loading viewer:

    check_screenshot.py SHOT.png [--min-robot-pct P] [--min-colours N]

* the screenshot is at least 800 x 600;
* at least P % (default 0.5) of its pixels have the hue of the arms' URDF blue (`ur_blue`,
  0.25 0.55 0.80: hue 205 deg), shaded: hue 195-215 deg, saturation 0.35-0.9, value >= 0.35 —
  the viewer's chrome is grey but for its blue selection highlight (0.26 % of an empty
  viewer's welcome page), so the rest come from the robots drawn in 3D, the tool and its image;
* at least N (default 4000) distinct colours: images, shading and plots, not flat panels.

Prints the figures; exit status 0 when both hold, 1 otherwise. Uses Pillow and numpy (both come
with rerun-sdk in the project's .venv).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("shot", type=Path)
    ap.add_argument("--min-robot-pct", type=float, default=0.5)
    ap.add_argument("--min-colours", type=int, default=4000)
    args = ap.parse_args()
    if not args.shot.is_file():
        print(f"check_screenshot: {args.shot} does not exist", file=sys.stderr)
        return 1
    img = Image.open(args.shot).convert("RGB")
    w, h = img.size
    hsv = np.asarray(img.convert("HSV")).astype(float) / 255.0
    hue_deg, sat, val = hsv[..., 0] * 360.0, hsv[..., 1], hsv[..., 2]
    blue = (hue_deg >= 195) & (hue_deg <= 215) & (sat >= 0.35) & (sat <= 0.9) & (val >= 0.35)
    robot_pct = 100.0 * float(blue.mean())
    rgb = np.asarray(img).reshape(-1, 3).astype(np.int64)
    colours = len(np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2]))
    print(f"check_screenshot: {args.shot}: {w} x {h}, robot-blue {robot_pct:.2f} %, {colours} colours")
    failures = []
    if w < 800 or h < 600:
        failures.append(f"{w} x {h} is smaller than 800 x 600")
    if robot_pct < args.min_robot_pct:
        failures.append(f"robot-blue pixels {robot_pct:.2f} % < {args.min_robot_pct} %: no robots drawn?")
    if colours < args.min_colours:
        failures.append(f"{colours} colours < {args.min_colours}: an empty viewer?")
    for f in failures:
        print(f"check_screenshot: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
