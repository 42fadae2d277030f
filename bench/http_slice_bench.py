#!/usr/bin/python3
"""How fast a slice of a served kernel reaches an HTTP client and the web page (loopback).

Starts viabd (--http-listen 127.0.0.1:0) on a temporary store holding KERNEL (a symbolic link),
then, for each of four axis pairs, asks POST /v1/kernels/{name}:slice RUNS times with the other
axes at a different node each time:
  - from Python (http.client, one kept-alive connection): request to parsed JSON;
  - in headless Chromium (if installed), the page's own fetch + JSON parse, and a slider move on
    the page until the heatmap is redrawn (what a user waits for).
Prints the median and the 90th percentile of each, in ms. Results: docs/performance.md,
"Web page and HTTP API".

    bench/http_slice_bench.py --viabd build/server/viabd --kernel out/demo/reduced_aircraft.h5
"""

import argparse
import http.client
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "web"))
from cdp import Browser, find_chromium  # noqa: E402
from viabd_http import Viabd, request  # noqa: E402


def node(axis, i):
    n = axis["nodes"]
    periodic = axis.get("boundary") == "PERIODIC"
    return axis["lower"] + i * (axis["upper"] - axis["lower"]) / (n if periodic else n - 1)


def stats(ms):
    ms = sorted(ms)
    return statistics.median(ms), ms[min(len(ms) - 1, int(0.9 * len(ms)))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--viabd", required=True)
    ap.add_argument("--kernel", required=True)
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    os.environ["VIABD"] = os.path.abspath(args.viabd)
    work = tempfile.mkdtemp(prefix="viab-http-bench-")
    store = os.path.join(work, "store")
    os.makedirs(store)
    name = "bench"
    os.symlink(os.path.abspath(args.kernel), os.path.join(store, name + ".h5"))
    server = Viabd(store)
    try:
        info = request(server.url + f"/v1/kernels/{name}").json()
        axes = info["axes"]
        print(f"kernel: {info['title']} ({int(info['nodes']):,} nodes, "
              f"{' x '.join(str(a['nodes']) for a in axes)})")
        print(f"machine: {os.cpu_count()} cores; {args.runs} slices per row; ms median / p90")
        names = [a["name"] for a in axes]
        pairs = [(names[0], names[1])]
        if len(names) >= 7:
            pairs = [(names[0], names[1]), (names[2], names[4]), (names[3], names[5]),
                     (names[1], names[6])]
        bodies = {}
        for x, y in pairs:
            others = [a for a in axes if a["name"] not in (x, y)]
            bodies[(x, y)] = [json.dumps({"xAxis": x, "yAxis": y, "at": {
                a["name"]: node(a, (r + k) % a["nodes"]) for k, a in enumerate(others)}})
                for r in range(args.runs)]
        conn = http.client.HTTPConnection("127.0.0.1", server.port)
        all_ms = []
        for (x, y), bs in bodies.items():
            ms = []
            for b in bs:
                t = time.perf_counter()
                conn.request("POST", f"/v1/kernels/{name}:slice", b,
                             {"Content-Type": "application/json"})
                r = conn.getresponse()
                s = json.loads(r.read())
                ms.append(1000 * (time.perf_counter() - t))
                assert r.status == 200, s
            all_ms += ms
            print(f"python  {x} x {y} ({len(s['x'])} x {len(s['y'])}): "
                  f"{stats(ms)[0]:.2f} / {stats(ms)[1]:.2f}")
        print(f"python  all pairs: {stats(all_ms)[0]:.2f} / {stats(all_ms)[1]:.2f}")
        if not find_chromium():
            print("(no chromium: the browser rows are skipped)")
            return
        b = Browser()
        try:
            b.navigate(server.url + f"/#/kernel/{name}")
            b.wait_for("document.getElementById('slice') && "
                       "document.getElementById('slice').dataset.drawn")
            all_ms = []
            for (x, y), bs in bodies.items():
                ms = b.evaluate(f"""(async () => {{
                    const out = [];
                    for (const body of {json.dumps(bs)}) {{
                      const t = performance.now();
                      const r = await fetch('/v1/kernels/{name}:slice', {{method: 'POST',
                        headers: {{'Content-Type': 'application/json'}}, body}});
                      await r.json();
                      out.push(performance.now() - t);
                    }}
                    return out; }})()""", timeout=120)
                all_ms += ms
                print(f"browser fetch {x} x {y}: {stats(ms)[0]:.2f} / {stats(ms)[1]:.2f}")
            print(f"browser fetch all pairs: {stats(all_ms)[0]:.2f} / {stats(all_ms)[1]:.2f}")
            # A slider moved on the page until the heatmap is redrawn: one node per run, back
            # and forth across the first slider's axis.
            ms = b.evaluate(f"""(async () => {{
                const input = document.querySelector('#sliders input[type=range]');
                const canvas = document.getElementById('slice');
                const out = [];
                for (let r = 0; r < {args.runs}; r++) {{
                  const drawn = canvas.dataset.drawn;
                  const max = Number(input.max);
                  input.value = (Number(input.value) + 1) % (max + 1);
                  const t = performance.now();
                  input.dispatchEvent(new Event('input'));
                  while (canvas.dataset.drawn === drawn) await new Promise(
                      (ok) => requestAnimationFrame(ok));
                  out.push(performance.now() - t);
                }}
                return out; }})()""", timeout=120)
            print(f"browser slider -> redrawn ({names[2]} moved): "
                  f"{stats(ms)[0]:.2f} / {stats(ms)[1]:.2f}")
        finally:
            b.close()
    finally:
        server.stop()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
