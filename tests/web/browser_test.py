#!/usr/bin/python3
"""viabd's web page in headless Chromium, against a real viabd on loopback (ctest -L web).

Chromium is driven over the DevTools protocol's pipe (tests/web/cdp.py, standard library only).
The page must load without console errors, CSP violations or failed loads; list the store's
kernels; colour the double integrator's slice viable exactly where the server's Value says
V <= 0; redraw a 7-D kernel's slice with the new fixed value when a slider moves; follow a
submitted job to 100 % and then list its kernel; ask for the token, and say when it is wrong;
show the server's own message for a bad spec. Screenshots of each view go to $VIAB_SCREENSHOTS
when it is set (docs/images/ is made that way: scripts/web-screenshots.sh).

Exit 77 (skipped) when no Chromium is installed (scripts/install-deps.sh installs it).
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from cdp import Browser, find_chromium  # noqa: E402
from viabd_http import Viabd, example_spec, request, small_7d_spec, solve  # noqa: E402

TOKEN = "s3cret"
SHOTS = os.environ.get("VIAB_SCREENSHOTS", "")


def is_viable_colour(rgb):
    """The page's viable colours are greens; its others are grey-blues (app.js colourOf)."""
    r, g, b = rgb[:3]
    return g > r + 20 and g > b + 20


class Page(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="viab-web-")
        store = os.path.join(cls.work, "store")
        cls.server = Viabd(store, "--token", TOKEN, "--rescan-every", "0.5")
        cls.url = cls.server.url
        for spec, name in ((example_spec("double_integrator.json"), "di"),
                           (small_7d_spec(3), "aircraft7")):
            job = solve(cls.server, spec, name, token=TOKEN)
            assert job["state"] == "SUCCEEDED", job
        # A verified copy (viabsolve verify writes the closed-loop figures into the file),
        # moved into the store for the rescan to load.
        verified = os.path.join(cls.work, "di_verified.h5")
        shutil.copy(os.path.join(store, "di.h5"), verified)
        subprocess.run([os.environ["VIABSOLVE"], "verify", verified, "--samples", "20",
                        "--horizon", "2"], check=True, capture_output=True, timeout=120)
        os.rename(verified, os.path.join(store, "di_verified.h5"))
        # And one to delete from the page.
        shutil.copy(os.path.join(store, "di.h5"), os.path.join(cls.work, "doomed.h5"))
        os.rename(os.path.join(cls.work, "doomed.h5"), os.path.join(store, "doomed.h5"))
        deadline = time.time() + 30
        while (request(cls.url + "/v1/kernels/di_verified").status != 200 or
               request(cls.url + "/v1/kernels/doomed").status != 200):
            assert time.time() < deadline, "the copied kernels were not loaded"
            time.sleep(0.2)
        cls.browser = Browser()

    @classmethod
    def tearDownClass(cls):
        cls.browser.close()
        cls.server.stop()
        shutil.rmtree(cls.work, ignore_errors=True)

    def setUp(self):
        self.b = self.browser
        # A fresh document: no token in memory.
        self.b.navigate(self.url + "/")
        self.b.errors.clear()
        # The HTTP statuses a test provokes on purpose (the browser logs each as an error).
        self.expected_statuses = []

    def tearDown(self):
        self.b.pump(0.1)
        errors = [e for e in self.b.errors
                  if not (e[0] == "log" and e[1].startswith("network: ") and "/v1/" in e[1] and
                          any(f"status of {s} " in e[1] for s in self.expected_statuses))]
        self.assertEqual(errors, [], "console errors, CSP violations or failed loads")

    def go(self, hash_):
        """A view of the page already loaded, as its links do."""
        self.b.evaluate(f"location.hash = {json.dumps(hash_)}")

    def jobs_view(self):
        """The jobs view with its list and examples loaded: clicks then land where aimed."""
        self.go("#/jobs")
        self.b.wait_for("document.querySelectorAll('tr[data-job]').length >= 1 &&"
                        " document.querySelectorAll('#example option').length > 1",
                        what="the job list and the examples")

    def shot(self, name):
        if SHOTS:
            os.makedirs(SHOTS, exist_ok=True)
            self.b.screenshot(os.path.join(SHOTS, name))

    def wait_drawn(self, after=0):
        return int(self.b.wait_for(
            f"(() => {{ const c = document.getElementById('slice');"
            f" return c && Number(c.dataset.drawn || 0) > {after} && c.dataset.drawn; }})()",
            what="the slice drawn"))

    def set_token(self, token):
        self.b.click("#token-button")
        self.b.evaluate("document.getElementById('token-input').value = ''")
        self.b.type_text("#token-input", token)
        self.b.click("#token-save")

    # --- the views ---

    def test_lists_kernels(self):
        names = self.b.wait_for("document.body.dataset.kernels", what="the kernel list")
        listed = sorted(k["name"] for k in request(self.url + "/v1/kernels").json()["kernels"])
        self.assertIn("di_verified", listed)
        self.assertNotIn("doomed", listed, "test_delete_kernel runs first")
        self.assertEqual(sorted(names.split(",")), listed)
        self.assertIn("aircraft7", listed)
        row = self.b.evaluate("[...document.querySelectorAll('tr[data-kernel=di] td')]"
                              ".map(td => td.textContent)")
        self.assertEqual(row[0], "di")
        self.assertEqual(row[1], "double_integrator")
        self.assertIn("101 × 101", row[2])
        self.assertEqual(row[3], "upwind / none")
        fraction = request(self.url + "/v1/kernels/di").json()["stats"]["kernelFraction"]
        self.assertEqual(row[4], f"{100 * fraction:.1f} %")
        self.shot("web-kernels.png")

    def test_slice_is_viable_exactly_where_v_is_not_positive(self):
        self.go("#/kernel/di")
        self.wait_drawn()
        g = self.b.evaluate("window.viabPage.geometry")
        s = self.b.evaluate("window.viabPage.slice")
        nx, ny = g["nx"], g["ny"]
        self.assertEqual((nx, ny), (101, 101))
        nodes = [(ix, iy) for ix in range(0, nx, 4) for iy in range(0, ny, 4)]
        # V from the API itself, not from the page.
        states = [{"x": [s["x"][ix], s["y"][iy]]} for ix, iy in nodes]
        values = request(self.url + "/v1/kernels/di:value", "POST",
                         {"states": states}).json()["values"]
        centres = [[g["left"] + (ix + 0.5) * g["cellWidth"],
                    g["top"] + (ny - 1 - iy + 0.5) * g["cellHeight"]] for ix, iy in nodes]
        pixels = self.b.evaluate(f"""(() => {{
            const ctx = document.getElementById('slice').getContext('2d');
            return {json.dumps(centres)}.map(([x, y]) =>
                Array.from(ctx.getImageData(Math.floor(x), Math.floor(y), 1, 1).data)); }})()""")
        inside = [v <= 0 for v in values]
        self.assertTrue(any(inside) and not all(inside), "both kinds of node are checked")
        wrong = [(n, v, p) for n, v, p in zip(nodes, values, pixels)
                 if is_viable_colour(p) != (v <= 0)]
        self.assertEqual(wrong, [], "nodes whose colour disagrees with the sign of V")
        # The cursor's readout: V at the node under the mouse, and the feedback.
        ix, iy = 50, 70
        x, y = (g["left"] + (ix + 0.5) * g["cellWidth"], g["top"] + (ny - 1 - iy + 0.5) *
                g["cellHeight"])
        box = self.b.evaluate("(() => { const r = document.getElementById('slice')"
                              ".getBoundingClientRect(); return [r.left, r.top]; })()")
        self.b.mouse("mouseMoved", box[0] + x, box[1] + y)
        u = self.b.wait_for("(() => { const e = document.getElementById('readout-u');"
                            " return e && e.textContent !== '…' && e.textContent; })()",
                            what="u* at the cursor")
        fb = request(self.url + "/v1/kernels/di:feedback", "POST",
                     {"queries": [{"state": {"x": [s["x"][ix], s["y"][iy]]},
                                   "tau": float(self.b.evaluate(
                                       "document.getElementById('tau').value"))}]}).json()
        self.assertEqual(u, f"u = {fb['results'][0]['u'][0]:g} m/s^2")
        self.shot("web-kernel.png")

    def test_rollout_from_a_clicked_state(self):
        self.go("#/kernel/di")
        self.wait_drawn()
        g = self.b.evaluate("window.viabPage.geometry")
        s = self.b.evaluate("window.viabPage.slice")
        ix, iy = 60, 45
        box = self.b.evaluate("(() => { const r = document.getElementById('slice')"
                              ".getBoundingClientRect(); return [r.left, r.top]; })()")
        x = box[0] + g["left"] + (ix + 0.5) * g["cellWidth"]
        y = box[1] + g["top"] + (g["ny"] - 1 - iy + 0.5) * g["cellHeight"]
        self.b.evaluate("document.getElementById('rollout-wind').value = 'WIND_ADVERSARY'")
        self.b.mouse("mouseMoved", x, y)
        self.b.mouse("mousePressed", x, y)
        self.b.mouse("mouseReleased", x, y)
        shown = json.loads(self.b.wait_for(
            "(() => { const e = document.getElementById('rollout-last');"
            " return e && e.dataset.state; })()", what="the rollout"))
        # The same flight asked of the API directly: the page's last state is the RPC's.
        tau = float(self.b.evaluate("document.getElementById('tau').value"))
        r = request(self.url + "/v1/kernels/di:rollout", "POST",
                    {"start": {"x": [s["x"][ix], s["y"][iy]]}, "horizonS": 10, "tauS": tau,
                     "wind": "WIND_ADVERSARY", "policy": {"rule": "PLAIN"}}).json()
        self.assertEqual(shown, r["samples"][-1]["state"])
        # Every curve is drawn: x, y, the command, the wind, V; each canvas holds the curve's
        # colour.
        counts = self.b.evaluate("""[...document.querySelectorAll('#rollout-plots canvas')]
            .map(c => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
              let n = 0;
              for (let i = 0; i < d.length; i += 4)
                if (d[i] < 80 && d[i + 1] > 70 && d[i + 1] < 130 && d[i + 2] > 160) n++;
              return n; })""")
        self.assertEqual(len(counts), 5)
        self.assertTrue(all(n > 20 for n in counts), counts)
        self.shot("web-rollout.png")

    def test_delete_kernel(self):
        self.b.wait_for("(document.body.dataset.kernels || '').includes('doomed')")
        self.set_token(TOKEN)
        self.b.click("tr[data-kernel=doomed] button")
        self.assertEqual(self.b.evaluate("document.querySelector('tr[data-kernel=doomed] button')"
                                         ".textContent"), "Confirm delete")
        self.b.click("tr[data-kernel=doomed] button")
        self.b.wait_for("!document.querySelector('tr[data-kernel=doomed]')",
                        what="the row gone")
        self.assertEqual(request(self.url + "/v1/kernels/doomed").status, 404)

    def test_delete_a_finished_job(self):
        self.jobs_view()
        self.set_token(TOKEN)
        job = next(j for j in request(self.url + "/v1/jobs").json()["jobs"]
                   if j["name"] == "aircraft7")
        self.b.click(f"tr[data-job=\"{job['id']}\"] button")
        self.b.wait_for(f"!document.querySelector('tr[data-job=\"{job['id']}\"]')",
                        what="the job's row gone")
        self.assertEqual(request(self.url + "/v1/jobs/" + job["id"]).status, 404)
        self.assertEqual(request(self.url + "/v1/kernels/aircraft7").status, 200,
                         "the kernel stays")

    def test_verification_figures_shown(self):
        self.go("#/kernel/di_verified")
        v = request(self.url + "/v1/kernels/di_verified").json()["verification"]
        rows = self.b.wait_for("[...document.querySelectorAll('#verification tbody tr')]"
                               ".map(tr => [...tr.children].map(td => td.textContent))",
                               what="the verification table")
        self.assertEqual(len(rows), len(v["cases"]))
        for row, c in zip(rows, v["cases"]):
            self.assertEqual(row[:3], [c["policy"], c["wind"],
                                       f"{c['leaks']} / {c['viableStarts']}"])

    def test_slider_moves_the_slice_of_a_7d_kernel(self):
        self.go("#/kernel/aircraft7")
        drawn = self.wait_drawn()
        before = self.b.evaluate("document.getElementById('slice').toDataURL()")
        shown = self.b.evaluate("document.getElementById('fixed-gamma_K').textContent")
        self.assertEqual(shown, "0 deg")  # the middle node of [-2, 2] deg, 3 nodes
        requests = self.b.evaluate("window.viabPage.sliceRequests")
        # A real key press on the slider (the browser moves it one node and fires input).
        self.b.key("#slider-gamma_K", "ArrowRight", "ArrowRight", 39)
        self.wait_drawn(drawn)
        self.assertEqual(self.b.evaluate("window.viabPage.sliceRequests"), requests + 1)
        self.assertEqual(self.b.evaluate("document.getElementById('fixed-gamma_K').textContent"),
                         "2 deg")
        s = self.b.evaluate("window.viabPage.slice")
        self.assertEqual(s["fixed"][2], 2)
        after = self.b.evaluate("document.getElementById('slice').toDataURL()")
        self.assertNotEqual(before, after, "the picture changed")
        # The page's picture is the server's slice at the new node.
        direct = request(self.url + "/v1/kernels/aircraft7:slice", "POST",
                         {"xAxis": "h", "yAxis": "V_K", "at": {
                             a: v for a, v in zip(["h", "V_K", "gamma_K", "chi_K", "alpha_K",
                                                   "mu_K", "delta_T"], s["fixed"])
                             if a not in ("h", "V_K")}}).json()
        self.assertEqual(direct["values"], s["values"])
        self.shot("web-kernel-7d.png")

    def test_job_progress_to_100_then_listed(self):
        self.jobs_view()
        self.set_token(TOKEN)
        self.b.evaluate("""(() => { const s = document.getElementById('example');
            s.value = 'double_integrator.json'; s.dispatchEvent(new Event('change')); })()""")
        self.b.wait_for("document.getElementById('spec').value.includes('double_integrator')")
        self.b.evaluate("document.getElementById('job-name').value = ''")
        self.b.type_text("#job-name", "webjob")
        self.b.click("#submit")
        job_id = self.b.wait_for(
            "(() => { for (const tr of document.querySelectorAll('tr[data-job]'))"
            " if (tr.children[1].textContent === 'webjob') return tr.dataset.job; })()",
            what="the submitted job's row")
        pct = self.b.wait_for(
            f"(() => {{ const tr = document.querySelector('tr[data-job=\"{job_id}\"]');"
            f" return tr && tr.dataset.state === 'SUCCEEDED' &&"
            f" tr.querySelector('.pct').textContent; }})()", timeout=60, what="100 %")
        self.assertEqual(pct, "100 %")
        self.assertEqual(request(self.url + "/v1/jobs/" + job_id).json()["state"], "SUCCEEDED")
        self.shot("web-jobs.png")
        # The row links to the kernel, and the list has it.
        self.b.click(f"tr[data-job=\"{job_id}\"] a")
        self.wait_drawn()
        self.go("#/")
        self.b.wait_for("(document.body.dataset.kernels || '').split(',').includes('webjob')",
                        what="webjob in the kernel list")

    def test_token_asked_and_wrong_token_shown(self):
        self.expected_statuses = [401]
        self.jobs_view()
        self.b.evaluate("document.getElementById('spec').value = " +
                        json.dumps(json.dumps(example_spec("double_integrator.json"))))
        self.b.click("#submit")
        msg = self.b.wait_for("!document.getElementById('token-panel').hidden &&"
                              " document.getElementById('token-message').textContent",
                              what="the token panel")
        self.assertIn("needs a token", msg)
        self.b.type_text("#token-input", "not-the-token")
        self.b.click("#token-save")
        msg = self.b.wait_for("(() => { const m = document.getElementById('token-message');"
                              " return m.className === 'bad' && m.textContent; })()",
                              what="the wrong-token message")
        self.assertIn("Wrong token", msg)
        self.assertIn("invalid bearer token", msg)
        self.shot("web-token.png")
        # The right one runs the waiting call.
        self.b.evaluate("document.getElementById('token-input').value = ''")
        self.b.type_text("#token-input", TOKEN)
        self.b.click("#token-save")
        self.b.wait_for("document.getElementById('token-panel').hidden", what="the panel closed")
        self.b.wait_for("document.querySelectorAll('tr[data-job]').length > 0")

    def test_bad_spec_shows_the_servers_message(self):
        self.expected_statuses = [400]
        self.jobs_view()
        self.set_token(TOKEN)
        spec = example_spec("double_integrator.json")
        spec["axes"][1]["upper"] = -5  # below its lower bound
        self.b.evaluate("document.getElementById('spec').value = " + json.dumps(json.dumps(spec)))
        self.b.click("#submit")
        shown = self.b.wait_for("document.getElementById('submit-error').textContent",
                                what="the error")
        direct = request(self.url + "/v1/jobs", "POST", {"spec": spec, "name": ""}, token=TOKEN)
        self.assertEqual(direct.status, 400)
        self.assertEqual(shown, direct.json()["message"])
        self.assertIn("axes[1]", shown)
        self.shot("web-bad-spec.png")

    def test_health(self):
        self.go("#/health")
        self.b.wait_for("(() => { const e = document.getElementById('health-status');"
                        " return e && e.textContent === 'SERVING'; })()", what="SERVING")
        # The second sample gives the rates.
        self.b.wait_for("!document.getElementById('tiles').textContent.includes('…')",
                        timeout=10, what="queries per second")
        self.shot("web-health.png")


if __name__ == "__main__":
    if not find_chromium():
        print("SKIP: no chromium (scripts/install-deps.sh installs Debian's chromium)")
        sys.exit(77)
    unittest.main(verbosity=2)
