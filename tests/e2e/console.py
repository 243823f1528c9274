#!/usr/bin/env python3
"""The web console in a real browser (Debian's chromium, driven by Playwright).

Starts `carina trial SCENE --supervisor web` (or `--backend ur --config CELL`), opens the URL
it prints in headless chromium, and supervises by pointer: reject the first segmentation,
draw the trachea and tumor boxes on the re-imaged capture, approve the tool check and the
cut, accept and approve the next cycle, and press STOP while its cut runs with the cautery on.
Checks that the run ends interrupted with the cautery off and that the console's record holds
each decision, and saves a screenshot of every screen in OUT/screens.

With --rehearse SCENE the same flow runs on the UR backend (`--backend ur`) against
`carina rehearse` (two fake UR controllers driving the twin; the scene at ten times the paper's
cut speed so that the real-time rehearsal takes a minute or two), and the rehearsal's ground
truth must show the cautery off and the UR10e still at the end.

usage: console.py BIN OUT (--scene SCENE | --rehearse SCENE) [--chromium PATH]
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

TIMEOUT_S = 300


# Every process started, killed on a failure.
CHILDREN = []


def fail(msg, proc=None):
    for p in CHILDREN + ([proc] if proc is not None else []):
        if p.poll() is None:
            p.kill()
    sys.exit(f"e2e console: FAILED: {msg}")


def api_state(base, token):
    with urllib.request.urlopen(f"{base}/api/state?token={token}", timeout=10) as r:
        return json.load(r)


def wait_state(base, token, what, ok, proc):
    t0 = time.time()
    while time.time() - t0 < TIMEOUT_S:
        if proc.poll() is not None:
            fail(f"the run ended (exit {proc.returncode}) while waiting for {what}")
        s = api_state(base, token)
        if ok(s):
            return s
        time.sleep(0.05)
    fail(f"waited {TIMEOUT_S} s for {what}", proc)


def pending(kind, after):
    return lambda s: s["pending"] is not None and s["pending"]["kind"] == kind and s["pending"]["id"] > after


def start_rehearsal(bin_, scene, out):
    """`carina rehearse` on a copy of `scene` at ten times the cut speed; the cell file."""
    root = scene.resolve().parent.parent
    (out / "scenes").mkdir(exist_ok=True)
    if not (out / "urdf").exists():
        os.symlink(root / "urdf", out / "urdf")
    text = scene.read_text().replace("speed_m_per_s = 0.002", "speed_m_per_s = 0.02")
    if "speed_m_per_s = 0.02" not in text:
        fail(f"{scene}: no cautery speed_m_per_s = 0.002 to speed up")
    fast = out / "scenes" / "fast.toml"
    fast.write_text(text)
    reh = out / "rehearsal"
    # The flow is the console's, not how soon a lost link is seen: a 1 s watchdog and state
    # timeout clears the few-hundred-millisecond freezes of a shared VM (tests/cli_rehearse.rs).
    proc = subprocess.Popen(
        [bin_, "rehearse", str(fast), "--out", str(reh), "--seconds", "900", "--ephemeral-ports",
         "--timeout-ms", "1000", "--ur10e-ip", "127.0.0.61", "--ur5-ip", "127.0.0.62"],
        stdout=subprocess.PIPE, stderr=open(out / "rehearsal.log", "w"), text=True, cwd=root)
    CHILDREN.append(proc)
    line = proc.stdout.readline()
    if "cell file" not in line:
        fail(f"the rehearsal did not start: {line!r}", proc)
    return proc, reh / "cell.toml"


def end_rehearsal(proc, out):
    """Ends the rehearsal (SIGINT, a second after the trial) and reads its ground truth."""
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        fail("the rehearsal did not end on SIGINT", proc)
    if proc.returncode != 0:
        fail(f"the rehearsal exited {proc.returncode} (see {out / 'rehearsal.log'})")
    return json.loads((out / "rehearsal" / "rehearsal.json").read_text())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin")
    ap.add_argument("out")
    ap.add_argument("--scene")
    ap.add_argument("--rehearse")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    a = ap.parse_args()
    out = Path(a.out)
    screens = out / "screens"
    screens.mkdir(parents=True, exist_ok=True)
    run_dir = out / "run"
    rehearsal = None
    if a.scene:
        cmd = [a.bin, "trial", a.scene, "--perception", "truth"]
    elif a.rehearse:
        rehearsal, cell = start_rehearsal(a.bin, Path(a.rehearse), out)
        cmd = [a.bin, "trial", "--backend", "ur", "--config", str(cell)]
    else:
        fail("give --scene or --rehearse")
    cmd += ["--supervisor", "web", "--cuts", "2", "--no-record", "--out", str(run_dir)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=open(out / "trial.log", "w"), text=True)
    CHILDREN.append(proc)
    url = None
    for line in proc.stdout:
        if line.startswith("console: "):
            url = line.split(" ", 1)[1].strip()
            break
    if not url:
        fail("the trial printed no console URL", proc)
    base, token = url.split("/?token=")
    shots = []
    intended = {}

    def shot(page, name):
        p = screens / f"{len(shots):02d}_{name}.png"
        page.screenshot(path=str(p), full_page=True)
        shots.append(p.name)

    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=a.chromium,
            headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"],
        )
        page = browser.new_page(viewport={"width": 1500, "height": 1000})
        page.goto(url)
        page.wait_for_selector("#link:text('live')", timeout=TIMEOUT_S * 1000)

        # Cycle 0: the capture and the detector's boxes, then reject (re-image).
        s = wait_state(base, token, "the first segmentation review", pending("segmentation", 0), proc)
        first = s["pending"]["id"]
        page.wait_for_selector("#approve:not([disabled])")
        page.wait_for_timeout(500)  # the capture image loads
        shot(page, "segmentation_review")
        page.fill("#reason", "e2e: re-image")
        page.click("#reject")

        # Draw both boxes by pointer on the re-imaged capture.
        s = wait_state(base, token, "the second segmentation review", pending("segmentation", first), proc)
        second = s["pending"]["id"]
        page.wait_for_selector("#seg-tools:not([hidden])")
        page.wait_for_timeout(500)
        w, h = s["image"]["width_px"], s["image"]["height_px"]
        box = page.locator("#canvas").bounding_box()
        view = page.evaluate("view")  # the part of the capture on the canvas (zoomed on the boxes)
        scale = box["width"] / view["w"]

        def at(x, y):
            return box["x"] + (x - view["x"]) * scale, box["y"] + (y - view["y"]) * scale

        for b in s["boxes"]:
            bb = b["bbox"]
            pad = 0.05 * max(bb["max_x_px"] - bb["min_x_px"], bb["max_y_px"] - bb["min_y_px"])
            x0, y0 = max(bb["min_x_px"] - pad, 0), max(bb["min_y_px"] - pad, 0)
            x1, y1 = min(bb["max_x_px"] + pad, w - 1), min(bb["max_y_px"] + pad, h - 1)
            intended[b["class"]] = [x0, y0, x1, y1]
            page.click(f"#draw-{b['class']}")
            page.mouse.move(*at(x0, y0))
            page.mouse.down()
            page.mouse.move(*at((x0 + x1) / 2, (y0 + y1) / 2), steps=5)
            page.mouse.move(*at(x1, y1), steps=5)
            page.mouse.up()
        shot(page, "boxes_drawn")
        page.click("#send-boxes")

        def approve_until_cut(after):
            last = after
            while True:
                s = wait_state(base, token, "a cut or tool-check review",
                               lambda s: s["pending"] is not None and s["pending"]["kind"] in ("cut", "tool_check")
                               and s["pending"]["id"] > last, proc)
                page.wait_for_selector(f"#review-kind:has-text('review {s['pending']['id']}')")
                if s["pending"]["kind"] == "cut":
                    return s["pending"]["id"]
                shot(page, "tool_check_review")
                page.click("#approve")
                last = s["pending"]["id"]

        cut = approve_until_cut(second)
        page.wait_for_timeout(500)
        shot(page, "cut_review")
        page.click("#approve")

        # Cycle 1: accept, approve, then STOP during its cut.
        s = wait_state(base, token, "cycle 1's segmentation review", pending("segmentation", cut), proc)
        page.wait_for_selector(f"#review-kind:has-text('review {s['pending']['id']}')")
        page.click("#approve")
        cut1 = approve_until_cut(s["pending"]["id"])
        page.click("#approve")
        wait_state(base, token, "cycle 1's cut with the cautery on",
                   lambda s: s["cycle"] == 1 and s["stage"] == "resect"
                   and s["status"] is not None and s["status"]["cautery_power_w"] > 0, proc)
        page.wait_for_selector("#cautery:has-text('ON')")
        shot(page, "cutting")
        page.click("#stop")
        page.wait_for_selector("#finished:has-text('run ended')", timeout=TIMEOUT_S * 1000)
        shot(page, "stopped")
        browser.close()

    try:
        proc.wait(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        fail("the run did not end after STOP", proc)
    if proc.returncode == 0:
        fail("a stopped run exited 0")
    summary = json.loads((run_dir / "summary.json").read_text())
    ended = summary["workflow"]["ended"]
    if ended.get("kind") != "interrupted":
        fail(f"ended {ended}, not interrupted")
    rec = [json.loads(l) for l in (run_dir / "console.jsonl").read_text().splitlines()]
    decisions = [(e["detail"], e["review"]) for e in rec if e["what"] == "decision"]
    want = [("reject", first), ("boxes", second)]
    if decisions[:2] != want or ("approve", cut) not in decisions or ("approve", cut1) not in decisions:
        fail(f"record {decisions}, expected {want} then the approvals of {cut} and {cut1}")
    drawn = next(e for e in rec if e["detail"] == "boxes")["boxes"]
    if sorted(b["class"] for b in drawn) != ["trachea", "tumor"]:
        fail(f"boxes recorded: {drawn}")
    for d in drawn:
        want = intended[d["class"]]
        got = [d["bbox"][k] for k in ("min_x_px", "min_y_px", "max_x_px", "max_y_px")]
        if max(abs(g - x) for g, x in zip(got, want)) > 1.5:
            fail(f"the {d['class']} box drawn by pointer arrived as {got}, not {want}")
    if not any(e["what"] == "stop" for e in rec):
        fail("no stop in the record")
    if a.scene:
        fin = summary["final_state"]
        if fin["cautery_power_w"] != 0.0 or fin["ur10e_joint_speed_rad_per_s"] > 1e-4:
            fail(f"the cell is not safe at the end: {fin}")
    if rehearsal is not None:
        truth = end_rehearsal(rehearsal, out)
        if truth["final_power_w"] != 0.0 or truth["final_ur10e_speed_rad_per_s"] > 1e-3:
            fail(f"the twin is not safe at the end: power {truth['final_power_w']} W, "
                 f"UR10e {truth['final_ur10e_speed_rad_per_s']} rad/s")
    print(json.dumps({"ok": True, "decisions": decisions, "screens": shots, "ended": ended}))


if __name__ == "__main__":
    main()
