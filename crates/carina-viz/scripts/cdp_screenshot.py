#!/usr/bin/env python3
"""Screenshot of a web page in headless Chromium, taken over the DevTools protocol once the page
has finished loading (stdlib only; used by screenshot.sh for the rerun web viewer).

    cdp_screenshot.py CHROMIUM URL OUT.png [--settle-s S] [--timeout-s T] [--loading-text TEXT]

Chromium's own `--screenshot --virtual-time-budget` fires before the viewer's WebAssembly has
compiled (virtual time runs ahead of the compile), so this waits in real time instead: until the
page's text no longer shows `--loading-text`, then `--settle-s` more seconds for the recording to
stream in, then captures. Exit 1 if the page never finishes loading within `--timeout-s`.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from urllib.parse import urlparse


class WebSocket:
    """The little of RFC 6455 a DevTools client needs (text frames, client masking)."""

    def __init__(self, url: str) -> None:
        u = urlparse(url)
        self.sock = socket.create_connection((u.hostname, u.port), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (
            f"GET {u.path} HTTP/1.1\r\nHost: {u.hostname}:{u.port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self.sock.sendall(req.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise ConnectionError("websocket handshake: connection closed")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ConnectionError(f"websocket handshake failed: {head[:200]!r}")

    def _read(self, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("websocket closed")
            buf += chunk
        return buf

    def send(self, text: str) -> None:
        data = text.encode()
        head = bytes([0x81])
        n = len(data)
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def recv(self) -> str:
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 0x8:
                raise ConnectionError("websocket closed by chromium")
            if opcode in (0x0, 0x1, 0x2):
                message += payload
                if b0 & 0x80:
                    return message.decode()


class Page:
    def __init__(self, ws_url: str) -> None:
        self.ws = WebSocket(ws_url)
        self.next_id = 0

    def call(self, method: str, **params: object) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def text(self) -> str:
        r = self.call("Runtime.evaluate", expression="document.body ? document.body.innerText : ''")
        return str(r.get("result", {}).get("value", ""))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("chromium")
    ap.add_argument("url")
    ap.add_argument("out", type=Path)
    ap.add_argument("--settle-s", type=float, default=20.0)
    ap.add_argument("--timeout-s", type=float, default=240.0)
    ap.add_argument("--loading-text", default="Loading")
    ap.add_argument("--width", type=int, default=1600)
    ap.add_argument("--height", type=int, default=1000)
    args = ap.parse_args()

    profile = tempfile.mkdtemp(prefix="carina-chromium-")
    cmd = [
        args.chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        # software WebGL (SwiftShader): the viewer needs WebGL or WebGPU, --disable-gpu alone
        # leaves neither.
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        f"--user-data-dir={profile}",
        f"--window-size={args.width},{args.height}",
        "--remote-debugging-address=127.0.0.1",
        "--remote-debugging-port=0",
        args.url,
    ]
    log = open(Path(profile) / "chromium.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    try:
        port_file = Path(profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not port_file.exists() or not port_file.read_text().strip():
            if proc.poll() is not None or time.monotonic() > deadline:
                print("cdp_screenshot: chromium did not start its DevTools endpoint", file=sys.stderr)
                print((Path(profile) / "chromium.log").read_text()[-3000:], file=sys.stderr)
                return 1
            time.sleep(0.2)
        port = int(port_file.read_text().split()[0])
        targets = []
        while not any(t.get("type") == "page" for t in targets):
            if time.monotonic() > deadline:
                print("cdp_screenshot: no page target", file=sys.stderr)
                return 1
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                targets = json.load(r)
            time.sleep(0.2)
        page = Page(next(t for t in targets if t.get("type") == "page")["webSocketDebuggerUrl"])

        page.call(
            "Emulation.setDeviceMetricsOverride",
            width=args.width,
            height=args.height,
            deviceScaleFactor=1,
            mobile=False,
        )
        t0 = time.monotonic()
        text = page.text()
        while args.loading_text in text or not text.strip() and time.monotonic() - t0 < 5:
            if time.monotonic() - t0 > args.timeout_s:
                print(f"cdp_screenshot: still loading after {args.timeout_s:.0f} s: {text[:300]!r}", file=sys.stderr)
                shot = page.call("Page.captureScreenshot", format="png")
                args.out.write_bytes(base64.b64decode(shot["data"]))
                return 1
            time.sleep(1.0)
            text = page.text()
        loaded_s = time.monotonic() - t0
        time.sleep(args.settle_s)
        shot = page.call("Page.captureScreenshot", format="png")
        args.out.write_bytes(base64.b64decode(shot["data"]))
        print(f"cdp_screenshot: page loaded after {loaded_s:.1f} s, captured {args.settle_s:.0f} s later")
        if text.strip():
            print(f"cdp_screenshot: page text: {text.strip()[:300]!r}")
        return 0
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


if __name__ == "__main__":
    sys.exit(main())
