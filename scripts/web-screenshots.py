#!/usr/bin/python3
"""The web page's screenshots in docs/images/ (web-*.png), taken in headless Chromium.

Starts viabd (--http-listen, a token) on a temporary store with the double integrator and air3D
solved through the page's API and, with --kernel, the demo kernel (12.3 M nodes: what
scripts/demo.sh leaves in out/demo/reduced_aircraft.h5); then shows each view as a user would
and saves it. A slow solve runs while the jobs view is taken, so that its progress shows.

    scripts/web-screenshots.py --viabd build/server/viabd [--kernel out/demo/reduced_aircraft.h5]
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, os.path.join(ROOT, "tests", "web"))
os.environ.setdefault("VIAB_SOURCE_DIR", ROOT)
from cdp import Browser  # noqa: E402
from viabd_http import Viabd, example_spec, request, solve  # noqa: E402

TOKEN = "demo-token"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--viabd", required=True)
    ap.add_argument("--kernel", help="a kernel file to serve as 'reduced_aircraft_demo'")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    args = ap.parse_args()
    os.environ["VIABD"] = os.path.abspath(args.viabd)
    work = tempfile.mkdtemp(prefix="viab-shots-")
    store = os.path.join(work, "store")
    os.makedirs(store)
    if args.kernel:
        os.symlink(os.path.abspath(args.kernel), os.path.join(store, "reduced_aircraft_demo.h5"))
    server = Viabd(store, "--token", TOKEN)
    b = Browser(width=1280, height=860)
    out = os.path.abspath(args.out)

    def shot(name):
        b.pump(0.3)
        b.screenshot(os.path.join(out, name))
        print("wrote", os.path.join(out, name))

    def click_node(ix, iy):
        g = b.evaluate("window.viabPage.geometry")
        box = b.evaluate("(() => { const r = document.getElementById('slice')"
                         ".getBoundingClientRect(); return [r.left, r.top]; })()")
        x = box[0] + g["left"] + (ix + 0.5) * g["cellWidth"]
        y = box[1] + g["top"] + (g["ny"] - 1 - iy + 0.5) * g["cellHeight"]
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            b.mouse(kind, x, y)

    def drawn():
        b.wait_for("document.getElementById('slice') && "
                   "document.getElementById('slice').dataset.drawn")

    try:
        solve(server, example_spec("double_integrator.json"), "double_integrator", token=TOKEN)
        solve(server, example_spec("air3d.json"), "air3d", token=TOKEN)
        b.navigate(server.url + "/")
        b.wait_for("document.body.dataset.kernels")
        shot("web-kernels.png")

        b.evaluate("location.hash = '#/kernel/double_integrator'")
        drawn()
        g = b.evaluate("window.viabPage.geometry")
        box = b.evaluate("(() => { const r = document.getElementById('slice')"
                         ".getBoundingClientRect(); return [r.left, r.top]; })()")
        # A click flies the model from the node (before any screenshot: a full-page capture
        # resizes the viewport for a moment).
        click_node(62, 30)
        b.wait_for("!!document.getElementById('rollout-last')")
        b.wait_for("(() => { const e = document.getElementById('readout-u');"
                   " return e && e.textContent !== '…'; })()")
        shot("web-kernel.png")

        if args.kernel:
            b.evaluate("location.hash = '#/kernel/reduced_aircraft_demo'")
            drawn()
            b.evaluate("""(() => { const s = document.getElementById('slice-y');
                s.value = 4; s.dispatchEvent(new Event('change')); })()""")  # alpha_K
            before = b.evaluate("document.getElementById('slice').dataset.drawn")
            b.key("#slider-gamma_K", "ArrowLeft", "ArrowLeft", 37)
            b.wait_for(f"document.getElementById('slice').dataset.drawn > {before}")
            g = b.evaluate("window.viabPage.geometry")
            box = b.evaluate("(() => { const r = document.getElementById('slice')"
                             ".getBoundingClientRect(); return [r.left, r.top]; })()")
            b.mouse("mouseMoved", box[0] + g["left"] + 7.5 * g["cellWidth"],
                    box[1] + g["top"] + 5.5 * g["cellHeight"])
            b.wait_for("(() => { const e = document.getElementById('readout-u');"
                       " return e && e.textContent !== '…'; })()")
            click_node(7, 5)
            b.wait_for("!!document.getElementById('rollout-last')", timeout=60)
            shot("web-kernel-7d.png")

        # A slow solve, watched live.
        spec = example_spec("double_integrator.json")
        spec["name"] = "double integrator, 601 x 601 nodes"
        spec["axes"][0]["nodes"] = spec["axes"][1]["nodes"] = 601
        spec["solver"] = {"tolerance": 1e-9}
        b.evaluate("location.hash = '#/jobs'")
        b.wait_for("document.querySelectorAll('#example option').length > 1 && "
                   "document.querySelectorAll('tr[data-job]').length >= 2")
        b.click("#token-button")
        b.type_text("#token-input", TOKEN)
        b.click("#token-save")
        b.evaluate("document.getElementById('spec').value = " +
                   json.dumps(json.dumps(spec, indent=2)))
        b.type_text("#job-name", "di601")
        b.click("#submit")
        b.wait_for("(() => { const tr = [...document.querySelectorAll('tr[data-job]')]"
                   ".find(t => t.children[1].textContent === 'di601');"
                   " const p = tr && tr.querySelector('.pct').textContent;"
                   " return p && parseInt(p) >= 20; })()", timeout=300)
        shot("web-jobs.png")
        job = [j for j in request(server.url + "/v1/jobs").json()["jobs"]
               if j["name"] == "di601"][0]
        request(server.url + f"/v1/jobs/{job['id']}:cancel", "POST", token=TOKEN)

        # The token asked for, then refused.
        b.navigate(server.url + "/?fresh#/jobs")  # a new document: no token
        b.wait_for("document.querySelectorAll('tr[data-job]').length >= 2")
        b.evaluate("""(() => { const s = document.getElementById('example');
            s.value = 'air3d.json'; s.dispatchEvent(new Event('change')); })()""")
        b.wait_for("document.getElementById('spec').value.includes('air3d')")
        b.click("#submit")
        b.wait_for("!document.getElementById('token-panel').hidden")
        b.type_text("#token-input", "not-the-token")
        b.click("#token-save")
        b.wait_for("document.getElementById('token-message').className === 'bad'")
        shot("web-token.png")

        # Some traffic for the health view's rates.
        for _ in range(50):
            request(server.url + "/v1/kernels/double_integrator:value", "POST",
                    {"states": [{"x": [0.1, 0.2]}]})
        b.navigate(server.url + "/#/health")
        b.wait_for("!document.getElementById('tiles').textContent.includes('…')", timeout=10)
        for _ in range(100):
            request(server.url + "/v1/kernels/double_integrator:feedback", "POST",
                    {"queries": [{"state": {"x": [0.1, 0.2]}, "tau": 0.01}]})
        time.sleep(2.5)
        shot("web-health.png")
        if b.errors:
            print("page errors:", b.errors)
    finally:
        b.close()
        server.stop()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
