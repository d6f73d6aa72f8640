#!/usr/bin/env python3
"""Frame time of the web player in headless Chromium (SwiftShader WebGL2) while orbiting.

  tests/web/bench_web_player.py --site DIR --pack PACK [--frames 300] [--path gpu|cpu]
                                [--size 800x600] [--screenshot OUT.png --azimuth A --elevation E]

DIR is a folder written by `eigenpack export-web` (or the build's player/web/site); PACK is copied
into it. The page (?bench=N) renders N frames of an orbit back to back -- blend the scores,
reconstruct, draw -- each synchronised with a one-pixel readPixels, and POSTs its timings to this
script's server (a real clock: --dump-dom needs virtual time, which freezes performance.now()).
With --screenshot it takes a picture of the page instead, through the DevTools protocol over
--remote-debugging-pipe, once the page has orbited into the direction in real time (so the
HUD's figures are measured, not virtual)."""
import argparse
import base64
import http.server
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading


def cdp_screenshot(cmd, out_path, ready):
    """Starts the browser with a DevTools pipe (fd 3 in, fd 4 out), waits for `ready`, captures the page."""
    to_chrome_r, to_chrome_w = os.pipe()
    from_chrome_r, from_chrome_w = os.pipe()

    def child_fds():
        os.dup2(to_chrome_r, 3)
        os.dup2(from_chrome_w, 4)

    browser = subprocess.Popen(cmd + ["--remote-debugging-pipe"], preexec_fn=child_fds, close_fds=False,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(to_chrome_r)
    os.close(from_chrome_w)
    reader = os.fdopen(from_chrome_r, "rb")
    buffered = b""
    next_id = [0]

    def call(method, params=None, session=None):
        next_id[0] += 1
        msg = {"id": next_id[0], "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(to_chrome_w, json.dumps(msg).encode() + b"\0")
        nonlocal buffered
        while True:
            while b"\0" not in buffered:
                chunk = reader.read1(1 << 20)
                if not chunk:
                    raise RuntimeError("browser closed the DevTools pipe")
                buffered += chunk
            raw, buffered = buffered.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == next_id[0]:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    try:
        if not ready.wait(120):
            sys.exit("screenshot: the page did not get ready within 120 s")
        targets = call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        session = call("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True})["sessionId"]
        shot = call("Page.captureScreenshot", {"format": "png"}, session)
        with open(out_path, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
    finally:
        browser.kill()
        browser.wait()
        os.close(to_chrome_w)
        reader.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--site", required=True)
    ap.add_argument("--pack", required=True)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--path", default="gpu")
    ap.add_argument("--blend", default="bilinear")
    ap.add_argument("--size", default="800x600")
    ap.add_argument("--screenshot")
    ap.add_argument("--azimuth", type=float, default=30)
    ap.add_argument("--elevation", type=float, default=15)
    ap.add_argument("--zoom", type=float, default=0.8)
    ap.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    ap.add_argument("--gl", choices=["swiftshader", "llvmpipe"], default="swiftshader",
                    help="WebGL2 through ANGLE's SwiftShader (headless, CI) or through Mesa's OpenGL "
                         "(llvmpipe; run under xvfb-run: the browser then uses the X display)")
    a = ap.parse_args()

    pack_name = os.path.basename(a.pack)
    if os.path.abspath(os.path.join(a.site, pack_name)) != os.path.abspath(a.pack):
        shutil.copyfile(a.pack, os.path.join(a.site, pack_name))
    results = []
    done = threading.Event()

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kw):
            super().__init__(*args, directory=a.site, **kw)

        def log_message(self, *args):
            pass

        def do_POST(self):
            body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
            results.append(json.loads(body))
            self.send_response(204)
            self.end_headers()
            done.set()

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    port = server.server_address[1]
    w, h = a.size.split("x")
    query = f"pack={pack_name}&path={a.path}&blend={a.blend}&az={a.azimuth}&el={a.elevation}&zoom={a.zoom}"
    profile = tempfile.mkdtemp(prefix="eigenpack-web-bench-")
    backend = (["--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"] if a.gl == "swiftshader"
               else ["--use-gl=angle", "--use-angle=gl", "--ignore-gpu-blocklist", "--enable-gpu"])
    common = [a.chromium, "--no-sandbox", *backend, f"--user-data-dir={profile}", "--no-first-run",
              f"--window-size={w},{h}"]
    try:
        if a.screenshot:
            url = f"http://127.0.0.1:{port}/index.html?{query}&ready=/ready"
            cdp_screenshot(common + [url], a.screenshot, done)
            print(f"wrote {a.screenshot} ({url})")
            return 0
        url = f"http://127.0.0.1:{port}/index.html?{query}&bench={a.frames}&report=/bench-result"
        browser = subprocess.Popen(common + [url], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            if not done.wait(300):
                sys.exit("bench: no result from the page within 300 s")
        finally:
            browser.kill()
            browser.wait()
        r = results[0]
        print(json.dumps(r))
        print(f"{pack_name}: {r['path']}, image {r['image'][0]}x{r['image'][1]}, canvas {r['canvas'][0]}x{r['canvas'][1]}, "
              f"{r['frames']} frames: mean {r['meanMs']:.2f} ms ({r['fps']:.1f} frames/s), median {r['medianMs']:.2f} ms, "
              f"p95 {r['p95Ms']:.2f} ms")
        return 0
    finally:
        server.shutdown()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
