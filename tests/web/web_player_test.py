#!/usr/bin/env python3
"""The web player in a real browser: bakes a tiny pack with the CLI, exports it with
`eigenpack export-web`, writes native CPU reference images (web_reference), serves the folder with
`python3 -m http.server` on 127.0.0.1 and loads the page in headless Chromium (SwiftShader WebGL2).
The page reconstructs a stored view and directions between stored views, reads the pixels back
(readPixels) and compares them with the references; its verdict comes out through --dump-dom.

The GPU path (shared shader, fp16 textures; a joint-RGBA pack with coded scores and a
per-channel pack with an fp32 basis), the same with Nibble4 textures and the CPU-in-wasm fallback
are checked within 2/255 per RGBA8 channel; the GPU path with snorm8 textures is run and reported, not held to it. Exit 77 (ctest SKIP_RETURN_CODE) when chromium or the built web
player is missing."""
import argparse
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

SKIP = 77

# The default project (the built-in phantom and its transfer function), shrunk: 64x64 views of a
# 32^3 phantom, 12 azimuths x 3 elevations -- renders and bakes in about a second.
def tiny_project(source_dir):
    with open(os.path.join(source_dir, "projects", "default", "project.json")) as f:
        p = json.load(f)
    p["name"] = "web-tiny"
    p["volume"] = {"phantom": {"kind": "shepp-logan", "size": 32, "supersample": 1}}
    p["view_set"].update({"azimuth_count": 12, "elevation_count": 3, "max_elevation_deg": 40})
    p["image"].update({"width": 64, "height": 64})
    p["render"]["step_voxels"] = 0.5
    p["bake"]["cell_size"] = 8
    return p


# A stored view, a direction between four stored views (bilinear), the same nearest, and one
# across the azimuth wrap.
CASES = ["view:13", "dir:45:10:bilinear", "dir:45:10:nearest", "dir:350:-15:bilinear"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"web test: {' '.join(map(str, cmd))} failed ({r.returncode}): {r.stderr.strip() or r.stdout.strip()}")
    return r.stdout


def serve(root):
    """python3 -m http.server on a free port; retried if another process takes the port first."""
    for _ in range(5):
        port = free_port()
        server = subprocess.Popen([sys.executable, "-m", "http.server", "--bind", "127.0.0.1", str(port)],
                                  cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(50):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/index.html", timeout=1).read()
                return server, port
            except OSError:
                if server.poll() is not None:
                    break
                time.sleep(0.1)
        server.kill()
        server.wait()
    sys.exit("web test: could not start python3 -m http.server")


def page_result(chromium, url, profile):
    """Loads the page and returns the JSON the page wrote into <pre id="result">."""
    cmd = [chromium, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           f"--user-data-dir={profile}", "--no-first-run", "--window-size=640,480",
           # Virtual time: the dump waits until the page has fetched, reconstructed and compared.
           "--virtual-time-budget=30000", "--dump-dom", url]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=90)
    m = re.search(r'<pre id="result"[^>]*>([^<]*)</pre>', r.stdout)
    if not m or not m.group(1).strip():
        sys.exit(f"web test: no result from {url} (chromium exit {r.returncode}); stderr tail:\n"
                 + "\n".join(r.stderr.strip().splitlines()[-10:]))
    text = m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    return json.loads(text)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--reference", required=True)
    ap.add_argument("--web-dir", required=True)
    ap.add_argument("--chromium", default="")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (its path is printed)")
    a = ap.parse_args()

    chromium = a.chromium or shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium or not os.path.exists(chromium):
        print("web test: SKIP: chromium not found")
        return SKIP
    if not os.path.isfile(os.path.join(a.web_dir, "eigenpack_player.wasm")):
        print(f"web test: SKIP: web player not built ({a.web_dir}; needs emscripten)")
        return SKIP

    tmp = tempfile.mkdtemp(prefix="eigenpack-web-test-")
    server = None
    try:
        project = tiny_project(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
        project_path = os.path.join(tmp, "tiny.json")
        with open(project_path, "w") as f:
            json.dump(project, f)
        pack = os.path.join(tmp, "tiny.epk")
        # A rate-distortion budget, so the page decodes entropy-coded scores as real packs need.
        run([a.cli, "bake", project_path, "-o", pack, "--target-psnr", "38"])
        site = os.path.join(tmp, "site")
        run([a.cli, "export-web", pack, "-o", site, "--web-dir", a.web_dir])
        run([a.reference, pack, os.path.join(site, "test"), *CASES])
        # The per-channel layout (R16F basis, four blocks a cell: the shader's EP_PER_CHANNEL) with
        # an fp32 file basis, on the GPU path.
        pack_pc = os.path.join(site, "tiny-per-channel.epk")
        run([a.cli, "bake", project_path, "-o", pack_pc, "--channels", "per-channel", "--storage", "fp32"])
        run([a.reference, pack_pc, os.path.join(site, "test-pc"), *CASES])

        server, port = serve(site)
        failed = False
        # (label, query, must pass): fp16 and nibble4 textures (nibble4: integer-level rows exact, the
        # others at 127 levels) and the CPU path are held to the tolerance; snorm8 (lossy where the
        # pack's coded rows exceed 127 levels) is reported only.
        for path, query, required in (
                ("gpu", "pack=tiny.epk&test=test/spec.json&path=gpu&format=fp16", True),
                ("cpu", "pack=tiny.epk&test=test/spec.json&path=cpu", True),
                ("gpu per-channel", "pack=tiny-per-channel.epk&test=test-pc/spec.json&path=gpu&format=fp16", True),
                ("gpu-nibble4", "pack=tiny.epk&test=test/spec.json&path=gpu&format=nibble4", True),
                ("gpu-nibble4w", "pack=tiny.epk&test=test/spec.json&path=gpu&format=nibble4w", True),
                ("gpu-nibble4w per-channel", "pack=tiny-per-channel.epk&test=test-pc/spec.json&path=gpu&format=nibble4w", True),
                ("gpu-snorm8", "pack=tiny.epk&test=test/spec.json&path=gpu&format=snorm8", False)):
            url = f"http://127.0.0.1:{port}/index.html?{query}"
            t0 = time.time()
            result = page_result(chromium, url, os.path.join(tmp, "profile-" + path.replace(" ", "-")))
            seconds = time.time() - t0
            if result.get("error"):
                print(f"web test [{path}]: FAIL: {result['error']}")
                failed = failed or required
                continue
            print(f"web test [{path}] {result.get('path')}: tolerance {result.get('tolerance')}/255, {seconds:.1f} s")
            for c in result["cases"]:
                views = " ".join(f"#{v['index']}x{v['weight']:.2f}" for v in c["views"])
                verdict = ("ok  " if c["pass"] else "FAIL") if required else "info"
                print(f"  {c['name']:24s} {verdict} max |diff| {c['maxDiff']}/255, "
                      f"mean {c['meanDiff']:.4f}, values > 1: {c['valuesOver1']}, non-zero ref values "
                      f"{c['nonZeroValues']}  views {views}")
                if required:
                    failed = failed or not c["pass"] or c["nonZeroValues"] == 0
            if path.startswith("gpu") and not result.get("path", "").startswith("gpu"):
                print(f"web test [{path}]: FAIL: the page fell back to the CPU path")
                failed = True
            if required:
                failed = failed or not result.get("ok")
        # A damaged pack: the page must say what is wrong, naming the file.
        with open(pack, "rb") as f:
            data = bytearray(f.read())
        data[len(data) // 2] ^= 0xFF
        with open(os.path.join(site, "broken.epk"), "wb") as f:
            f.write(data)
        result = page_result(chromium, f"http://127.0.0.1:{port}/index.html?pack=broken.epk",
                             os.path.join(tmp, "profile-broken"))
        message = result.get("error", "")
        print(f"web test [broken pack]: {message!r}")
        if result.get("ok") is not False or not message.startswith("broken.epk: "):
            print("web test [broken pack]: FAIL: expected a one-line error naming broken.epk")
            failed = True
        print("web test:", "FAIL" if failed else "PASS")
        return 1 if failed else 0
    finally:
        if server:
            server.kill()
            server.wait()
        if a.keep:
            print(f"web test: kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
