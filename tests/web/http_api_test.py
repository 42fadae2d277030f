#!/usr/bin/python3
"""viabd's HTTP/JSON API (--http-listen) against a real viabd on loopback, with urllib only.

Every endpoint is called and its answer checked against another endpoint or the spec (the
double integrator is solved through POST /v1/jobs itself); then more than 30 bad inputs each
get a google.rpc.Status-shaped error with grpc-gateway's HTTP status and a message naming what
is wrong, and the server keeps serving after each. The security headers (CSP, no cookies,
CORS off unless asked for), the token, TLS and the loopback rule are checked too.

Environment (tests/web/CMakeLists.txt): VIABD, VIAB_SOURCE_DIR.
"""

import http.client
import json
import os
import shutil
import socket
import ssl
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from viabd_http import Viabd, example_spec, request, solve  # noqa: E402

TOKEN = "s3cret"


class HttpApi(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="viab-http-")
        cls.server = Viabd(os.path.join(cls.work, "store"), "--token", TOKEN)
        cls.url = cls.server.url
        cls.job = solve(cls.server, example_spec("double_integrator.json"), "di", token=TOKEN)
        assert cls.job["state"] == "SUCCEEDED", cls.job

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        shutil.rmtree(cls.work, ignore_errors=True)

    def get(self, path, **kw):
        return request(self.url + path, **kw)

    def post(self, path, body=None, **kw):
        return request(self.url + path, "POST", body, **kw)

    def assertError(self, r, http_status, code, *words, bounded=True):
        """r is a google.rpc.Status JSON with this code whose message holds every word."""
        self.assertEqual(r.status, http_status, r.body)
        self.assertTrue(r.headers["Content-Type"].startswith("application/json"), r.headers)
        e = r.json()
        self.assertEqual(sorted(e), ["code", "details", "message"], e)
        self.assertEqual(e["code"], code, e)
        self.assertEqual(e["details"], [])
        for w in words:
            self.assertIn(w, e["message"])
        if bounded:
            self.assertLess(len(e["message"]), 1024, "an error never echoes unbounded input")
        # ... and the server keeps serving.
        self.assertEqual(self.get("/v1/health").json(), {"status": "SERVING"})
        return e

    # --- every endpoint ---

    def test_list_and_get_kernel(self):
        kernels = self.get("/v1/kernels").json()["kernels"]
        di = next(k for k in kernels if k["name"] == "di")
        self.assertEqual(di["model"], "double_integrator")
        self.assertEqual(di["dims"], 2)
        self.assertEqual(di["shape"], [101, 101])
        self.assertEqual(int(di["nodes"]), 101 * 101)  # uint64: a JSON string (canonical JSON)
        self.assertEqual(di["algorithm"], "upwind")
        self.assertGreater(int(di["fileBytes"]), 0)
        self.assertGreater(di["loadedUnix"], time.time() - 600)
        self.assertGreater(di["loadSeconds"], 0)
        info = self.get("/v1/kernels/di").json()
        self.assertEqual([a["name"] for a in info["axes"]], ["x", "y"])
        self.assertEqual(info["axes"][0]["unit"], "m")
        self.assertEqual(info["stats"]["kernelFraction"], di["kernelFraction"])
        self.assertEqual(info["controls"][0]["values"], [-1, 1])
        self.assertTrue(info["complete"])

    def test_slice_value_and_feedback_agree(self):
        s = self.post("/v1/kernels/di:slice", {"xAxis": "x", "yAxis": "y"}).json()
        self.assertEqual((s["xAxis"], s["yAxis"]), ("x", "y"))
        nx, ny = len(s["x"]), len(s["y"])
        self.assertEqual((nx, ny), (101, 101))
        self.assertEqual(len(s["values"]), nx * ny)
        # Value at the nodes is the slice's value there.
        picks = [(0, 0), (50, 50), (100, 3), (20, 77)]
        states = [{"x": [s["x"][ix], s["y"][iy]]} for ix, iy in picks]
        values = self.post("/v1/kernels/di:value", {"states": states}).json()["values"]
        for (ix, iy), v in zip(picks, values):
            self.assertAlmostEqual(v, s["values"][iy * nx + ix], places=5)
        self.assertLessEqual(min(s["values"]), 0)  # the kernel holds nodes
        self.assertGreater(max(s["values"]), 0)
        # The kernel field in the body may repeat the path's.
        same = self.post("/v1/kernels/di:value", {"kernel": "di", "states": states[:1]}).json()
        self.assertEqual(same["values"], values[:1])
        fb = self.post("/v1/kernels/di:feedback",
                       {"queries": [{"state": states[1], "tau": 0.01}], "tag": "7"}).json()
        self.assertEqual(fb["tag"], "7")
        r = fb["results"][0]
        self.assertIn(r["u"][0], (-1, 1))
        self.assertIn(r["v"][0], (-0.5, 0.5))
        self.assertAlmostEqual(r["value"], values[1], places=5)

    def test_rollout(self):
        req = {"start": {"x": [0.2, 0.1]}, "horizonS": 3, "tauS": 0.05, "wind": "WIND_ADVERSARY"}
        r = self.post("/v1/kernels/di:rollout", req).json()
        self.assertEqual([a["name"] for a in r["axes"]], ["x", "y"])
        samples = r["samples"]
        self.assertEqual(samples[0]["state"], [0.2, 0.1])
        self.assertAlmostEqual(samples[-1]["timeS"], 3 if not r["leftBox"] else r["exitTimeS"])
        self.assertEqual(int(r["decisions"]), len(samples) - 1)
        # V along the flight is the kernel's Value at the states flown.
        picks = samples[::10]
        values = self.post("/v1/kernels/di:value",
                           {"states": [{"x": s["state"]} for s in picks]}).json()["values"]
        for s, v in zip(picks, values):
            self.assertAlmostEqual(s["value"], v, places=5)
        self.assertError(self.post("/v1/kernels/di:rollout", dict(req, horizonS=-1)), 400, 3,
                         "horizon_s")
        self.assertError(self.post("/v1/kernels/di:rollout", dict(req, wind="BREEZE")), 400, 3,
                         "body")

    def test_jobs_list_get_watch_cancel(self):
        jobs = self.get("/v1/jobs").json()["jobs"]
        self.assertIn(self.job["id"], [j["id"] for j in jobs])
        j = self.get("/v1/jobs/" + self.job["id"]).json()
        self.assertEqual(j["state"], "SUCCEEDED")
        self.assertEqual(j["progress"]["fractionDone"], 1)
        # The watch of a finished job: one event, final, then the stream ends.
        r = self.get(f"/v1/jobs/{self.job['id']}:watch")
        self.assertEqual(r.status, 200)
        self.assertTrue(r.headers["Content-Type"].startswith("text/event-stream"))
        events = [e for e in r.body.decode().split("\n\n") if e.startswith("event: job")]
        self.assertEqual(len(events), 1, r.body)
        last = json.loads(events[0].split("data: ", 1)[1])
        self.assertEqual(last["state"], "SUCCEEDED")
        # A running job's watch streams its progress until the end; a queued one is cancelled.
        spec = example_spec("double_integrator.json")
        spec["axes"][0]["nodes"] = spec["axes"][1]["nodes"] = 401
        spec["solver"] = {"tolerance": 1e-9}
        a = self.post("/v1/jobs", {"spec": spec, "name": "slow"}, token=TOKEN).json()
        b = self.post("/v1/jobs", {"spec": spec, "name": "queued"}, token=TOKEN).json()
        c = self.post(f"/v1/jobs/{b['id']}:cancel", token=TOKEN).json()
        self.assertEqual(c["state"], "CANCELLED")
        self.assertEqual(self.get("/v1/jobs/" + b["id"]).json()["state"], "CANCELLED")
        self.post(f"/v1/jobs/{a['id']}:cancel", {"id": a["id"]}, token=TOKEN)
        r = self.get(f"/v1/jobs/{a['id']}:watch", timeout=60)
        states = [json.loads(e.split("data: ", 1)[1])["state"]
                  for e in r.body.decode().split("\n\n") if e.startswith("event: job")]
        self.assertEqual(states[-1], "CANCELLED", r.body[-500:])
        # DeleteJob over HTTP (issue 26): a finished job goes, with the token; then it is unknown.
        self.assertError(request(self.url + "/v1/jobs/" + b["id"], "DELETE"), 401, 16,
                         "authorization")
        r = request(self.url + "/v1/jobs/" + b["id"], "DELETE", token=TOKEN)
        self.assertEqual((r.status, r.json()), (200, {}))
        self.assertError(self.get("/v1/jobs/" + b["id"]), 404, 5, b["id"])
        # ListJobs pages (page_size and nextPageToken as query parameters / JSON fields).
        page = self.get("/v1/jobs?page_size=1").json()
        self.assertEqual(len(page["jobs"]), 1)
        rest = self.get("/v1/jobs?page_size=1000&page_token=" + page["nextPageToken"]).json()
        self.assertNotIn(page["jobs"][0]["id"], [j["id"] for j in rest["jobs"]])

    def test_sse_streams_progress(self):
        spec = example_spec("double_integrator.json")
        spec["axes"][0]["nodes"] = spec["axes"][1]["nodes"] = 201
        job = self.post("/v1/jobs", {"spec": spec, "name": "di201"}, token=TOKEN).json()
        r = self.get(f"/v1/jobs/{job['id']}:watch", timeout=120)
        events = [json.loads(e.split("data: ", 1)[1])
                  for e in r.body.decode().split("\n\n") if e.startswith("event: job")]
        self.assertGreaterEqual(len(events), 2, "progress before the end")
        self.assertEqual(events[-1]["state"], "SUCCEEDED")
        its = [int(e["progress"]["iteration"]) for e in events]
        self.assertEqual(its, sorted(its))
        self.assertIn("di201", [k["name"] for k in self.get("/v1/kernels").json()["kernels"]])

    def test_watch_streams_are_bounded(self):
        spec = example_spec("double_integrator.json")
        spec["axes"][0]["nodes"] = spec["axes"][1]["nodes"] = 601
        spec["solver"] = {"tolerance": 1e-12}
        job = self.post("/v1/jobs", {"spec": spec, "name": "long"}, token=TOKEN).json()
        opened = []
        try:
            for _ in range(8):  # half of the 16 pool threads
                c = http.client.HTTPConnection("127.0.0.1", self.server.port, timeout=10)
                c.request("GET", f"/v1/jobs/{job['id']}:watch")
                r = c.getresponse()
                self.assertEqual(r.status, 200)
                opened.append(c)
            self.assertError(self.get(f"/v1/jobs/{job['id']}:watch"), 429, 8, "streams")
            # Unary calls still have threads.
            self.assertEqual(self.get("/v1/kernels/di").status, 200)
        finally:
            for c in opened:
                c.close()
            self.post(f"/v1/jobs/{job['id']}:cancel", token=TOKEN)
        # The streams end with the job (a closed one is also noticed by its failed keep-alive
        # write within ~2 s), and their slots are free again.
        deadline = time.time() + 20
        while self.get(f"/v1/jobs/{job['id']}:watch", timeout=30).status != 200:
            self.assertLess(time.time(), deadline)
            time.sleep(0.5)

    def test_delete_kernel(self):
        solve(self.server, example_spec("double_integrator.json"), "doomed", token=TOKEN)
        self.assertError(request(self.url + "/v1/kernels/doomed", "DELETE"), 401, 16,
                         "authorization")
        self.assertError(request(self.url + "/v1/kernels/doomed", "DELETE", token="wrong"), 401,
                         16, "invalid bearer token")
        r = request(self.url + "/v1/kernels/doomed", "DELETE", token=TOKEN)
        self.assertEqual((r.status, r.json()), (200, {}))
        self.assertError(self.get("/v1/kernels/doomed"), 404, 5, "doomed")

    def test_health_metrics_and_page(self):
        self.assertEqual(self.get("/v1/health").json(), {"status": "SERVING"})
        self.assertEqual(self.get("/v1/health?service=viab.v1.KernelService").json(),
                         {"status": "SERVING"})
        self.get("/v1/kernels")
        m = self.get("/metrics")
        self.assertEqual(m.status, 200)
        self.assertRegex(m.body.decode(),
                         r'viabd_grpc_requests_total\{[^}]*method="ListKernels"[^}]*\} [1-9]')
        page = self.get("/")
        self.assertEqual(page.status, 200)
        self.assertIn(b'<script src="/web/app.js"', page.body)
        csp = page.headers["Content-Security-Policy"]
        self.assertIn("script-src 'self'", csp)
        self.assertIn("default-src 'none'", csp)
        self.assertNotIn("unsafe", csp)
        for path in ("/web/app.js", "/web/app.css", "/web/examples/index.json"):
            r = self.get(path)
            self.assertEqual(r.status, 200, path)
        names = self.get("/web/examples/index.json").json()
        self.assertIn("double_integrator.json", names)
        di = self.get("/web/examples/double_integrator.json").json()
        self.assertEqual(di, example_spec("double_integrator.json"))
        for r in (page, m, self.get("/v1/kernels"), self.get("/v1/kernels/nope")):
            self.assertIsNone(r.headers["Set-Cookie"])
            self.assertIsNone(r.headers["Access-Control-Allow-Origin"])  # CORS off by default

    # --- bad inputs: each a clear error, and the server keeps serving ---

    def test_bad_bodies(self):
        v = "/v1/kernels/di:value"
        self.assertError(self.post(v, b"{not json"), 400, 3, "body", "ValueRequest")
        self.assertError(self.post(v, b"[1, 2]"), 400, 3, "body")
        self.assertError(self.post(v, b'"a string"'), 400, 3, "body")
        self.assertError(self.post(v, {"states": [{"x": [0, 0]}], "stats": 1}), 400, 3, "stats")
        self.assertError(self.post(v, {"states": "x"}), 400, 3, "states")
        self.assertError(self.post(v, {"states": [{"x": ["a", 0]}]}), 400, 3, "body")
        self.assertError(self.post(v, {"states": [{"x": [0]}]}), 400, 3, "states[0].x", "2 states")
        self.assertError(self.post(v, {"states": [{"x": ["NaN", 0]}]}), 400, 3, "states[0].x[0]",
                         "finite")
        self.assertError(self.post(v, {"states": []}), 400, 3, "states", "empty")
        self.assertError(self.post(v, {"kernel": "other", "states": [{"x": [0, 0]}]}), 400, 3,
                         "kernel", "path")
        self.assertError(self.post(v, b'{"states": [{"x": [0, 0]}]}',
                                   headers={"Content-Type": "text/plain"}), 400, 3,
                         "Content-Type", "application/json")
        f = "/v1/kernels/di:feedback"
        self.assertError(self.post(f, {"queries": [{"state": {"x": [0, 0]}, "tau": 0}]}), 400, 3,
                         "queries[0].tau")
        self.assertError(self.post(f, {"queries": [{"state": {"x": [0, 0]}, "tau": 0.1,
                                                    "policy": {"rule": "NOPE"}}]}), 400, 3,
                         "body")
        self.assertError(self.post(f, {"queries": [], "tag": "abc"}), 400, 3, "body")
        s = "/v1/kernels/di:slice"
        self.assertError(self.post(s, {"xAxis": "x", "yAxis": "nope"}), 400, 3, "nope")
        self.assertError(self.post(s, {"xAxis": "x", "yAxis": "y", "at": {"x": "Infinity"}}),
                         400, 3, "at[x]", "finite")

    def test_defects_over_http(self):
        """Issue 26's defects, fixed in the service code both transports share, over HTTP."""
        f = "/v1/kernels/di:feedback"
        self.assertError(self.post(f, {"queries": [{"state": {"x": [0, 0]}, "tau": 0.001,
                                                    "policy": {"rule": "LOOKAHEAD",
                                                               "lookaheadS": 1e6}}]}),
                         400, 3, "queries[0].policy.lookahead_s")
        self.assertError(self.post(f, {"queries": [{"state": {"x": [0, 0]}, "tau": 0.1,
                                                    "policy": {"rule": "SAFETY_FILTER",
                                                               "lookaheadS": 0.5,
                                                               "nominal": [0],
                                                               "filterMargin": -1}}]}),
                         400, 3, "filter_margin")
        di = example_spec("double_integrator.json")
        for field in ("scheme", "timeStep", "algorithm", "acceleration"):
            bad = json.loads(json.dumps(di))
            bad["solver"][field] = 99
            self.assertError(self.post("/v1/jobs", {"spec": bad}, token=TOKEN), 400, 3,
                             "unknown value 99")
        bad = json.loads(json.dumps(di))
        bad["solver"]["memoryBudgetMib"] = str(1 << 44)
        self.assertError(self.post("/v1/jobs", {"spec": bad}, token=TOKEN), 429, 8,
                         "solver.memory_budget_mib")
        self.assertError(self.post("/v1/jobs", {"spec": di, "name": "n" * 100000}, token=TOKEN),
                         400, 3, "name")
        self.assertError(self.get("/v1/jobs?pageSize=5000"), 400, 3, "page_size")
        # The scheme is case-insensitive (RFC 7235).
        for scheme in ("bearer", "BEARER"):
            r = self.post("/v1/jobs/424242:cancel",
                          headers={"Authorization": f"{scheme} {TOKEN}"})
            self.assertError(r, 404, 5, "424242")

    def test_list_jobs_pages_in_order(self):
        """Every page walked with the lowerCamelCase parameters (test_jobs_* deletes a job)."""
        for i in range(3):
            spec = example_spec("double_integrator.json")
            for a in spec["axes"]:
                a["nodes"] = 11
            solve(self.server, spec, f"page-{i}", token=TOKEN)
        ids, token = [], ""
        for _ in range(100):
            page = self.get("/v1/jobs?pageSize=2" + (f"&pageToken={token}" if token else "")).json()
            self.assertLessEqual(len(page["jobs"]), 2)
            ids += [j["id"] for j in page["jobs"]]
            token = page["nextPageToken"]
            if not token:
                break
        self.assertGreaterEqual(len(ids), 4)
        self.assertEqual(ids, sorted(ids, key=int))
        self.assertEqual(len(ids), len(set(ids)))

    def test_bad_paths_methods_and_headers(self):
        self.assertError(self.get("/v1/kernel"), 404, 5, "no endpoint", "/v1/kernel")
        self.assertError(self.post("/v1/kernels/di:bogus", {}), 404, 5, "no endpoint")
        self.assertError(self.get("/v1/kernels/nope"), 404, 5, "nope")
        self.assertError(self.post("/v1/kernels/nope:value", {"states": [{"x": [0]}]}), 404, 5,
                         "nope")
        self.assertError(self.get("/v1/jobs/999999"), 404, 5, "999999")
        self.assertError(self.get("/v1/jobs/999999:watch"), 404, 5, "999999")
        self.assertError(self.post("/v1/jobs/999999:cancel", token=TOKEN), 404, 5, "999999")
        self.assertError(request(self.url + "/v1/kernels", "PUT", {}), 404, 5, "PUT")
        self.assertError(self.get("/v1/kernels?foo=1"), 400, 3, "query parameter foo")
        self.assertError(self.post("/v1/kernels/di:value?states=1", {}), 400, 3,
                         "query parameter states")
        self.assertError(self.get("/v1/kernels", headers={"Grpc-Timeout": "soon"}), 400, 3,
                         "Grpc-Timeout")
        self.assertError(self.get("/v1/kernels", headers={"Grpc-Timeout": "5X"}), 400, 3,
                         "Grpc-Timeout")
        # A passed deadline, and one too far to hold in a clock (no deadline, served).
        self.assertError(self.post("/v1/kernels/di:value", {"states": [{"x": [0, 0]}] * 4096},
                                   headers={"Grpc-Timeout": "1n"}), 504, 4, "deadline")
        self.assertEqual(self.get("/v1/kernels", headers={"Grpc-Timeout": "99999999H"}).status,
                         200)
        self.assertError(self.get("/v1/kernels", headers={"Host": "evil.example:80"}), 403, 7,
                         "Host", "loopback")
        self.assertError(self.get("/web/nothing.js"), 404, 5, "no such file")
        # The store's NOT_FOUND quotes the name cut short (issue 26's defect 9, in the service
        # code both transports share).
        e = self.assertError(self.get("/v1/kernels/" + "k" * 4000), 404, 5)
        self.assertIn("(4000 bytes)", e["message"])
        # A URI over cpp-httplib's limit.
        self.assertError(self.get("/v1/kernels/" + "k" * 20000), 414, 3, "URI", "limit")

    def test_bad_tokens_and_specs(self):
        di = example_spec("double_integrator.json")
        jobs = "/v1/jobs"
        self.assertError(self.post(jobs, {"spec": di}), 401, 16, "authorization")
        self.assertError(self.post(jobs, {"spec": di}, token="wrong"), 401, 16,
                         "invalid bearer token")
        self.assertError(self.post(jobs, {"spec": di}, headers={"Authorization": "Basic eDp5"}),
                         401, 16)
        self.assertError(self.post(jobs, {"spec": di}, headers={"Authorization": "Bearer"}), 401,
                         16)
        self.assertError(self.post(jobs, {}, token=TOKEN), 400, 3, "spec")
        bad = dict(di, model="no_such_model")
        self.assertError(self.post(jobs, {"spec": bad}, token=TOKEN), 400, 3, "no_such_model")
        bad = json.loads(json.dumps(di))
        bad["axes"][0]["nodes"] = -3
        self.assertError(self.post(jobs, {"spec": bad}, token=TOKEN), 400, 3, "body")
        bad = json.loads(json.dumps(di))
        bad["axes"][0]["lower"] = 5
        self.assertError(self.post(jobs, {"spec": bad}, token=TOKEN), 400, 3, "axes[0]")
        self.assertError(self.post(jobs, {"spec": di, "name": "../escape"}, token=TOKEN), 400, 3,
                         "name")
        self.assertError(self.post(jobs, {"spec": di, "colour": 1}, token=TOKEN), 400, 3,
                         "colour")
        self.assertError(self.post("/v1/jobs/1:cancel", token="wrong"), 401, 16)

    def test_huge_body(self):
        # Refused from its Content-Length, before the body is read.
        s = socket.create_connection(("127.0.0.1", self.server.port))
        s.sendall(b"POST /v1/kernels/di:value HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                  b"Content-Type: application/json\r\nContent-Length: 100000000\r\n\r\n{")
        s.settimeout(10)
        answer = b""
        while b"\r\n\r\n" not in answer or not answer.endswith(b"}"):
            chunk = s.recv(65536)
            if not chunk:
                break
            answer += chunk
        s.close()
        head, body = answer.split(b"\r\n\r\n", 1)
        self.assertIn(b" 413 ", head.split(b"\r\n")[0])
        e = json.loads(body)
        self.assertEqual(e["code"], 8)
        self.assertIn("over the limit", e["message"])
        self.assertEqual(self.get("/v1/health").json(), {"status": "SERVING"})

    def test_garbage_on_the_socket(self):
        for junk in (b"\x00\x01\x02 garbage\r\n\r\n", b"GET\r\n\r\n",
                     b"GET /v1/kernels HTTP/9.9\r\n\r\n"):
            s = socket.create_connection(("127.0.0.1", self.server.port))
            s.sendall(junk)
            s.settimeout(10)
            try:
                answer = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                answer = b""
            s.close()
            if answer:
                self.assertTrue(answer.startswith(b"HTTP/1.1 4"), answer[:80])
        self.assertEqual(self.get("/v1/health").json(), {"status": "SERVING"})


class HttpListener(unittest.TestCase):
    """The listener's flags: loopback rule, TLS, CORS."""

    def setUp(self):
        self.work = tempfile.mkdtemp(prefix="viab-http-flags-")

    def tearDown(self):
        shutil.rmtree(self.work, ignore_errors=True)

    def run_viabd(self, *args):
        return subprocess.run([os.environ["VIABD"], "--store", os.path.join(self.work, "s"),
                               "--listen", "127.0.0.1:0", *args], capture_output=True,
                              text=True, timeout=30)

    def test_refused_beyond_loopback_without_token(self):
        r = self.run_viabd("--http-listen", "0.0.0.0:0")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--http-listen 0.0.0.0:0: not a loopback address", r.stderr)
        r = self.run_viabd("--http-listen", "127.0.0.1")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--http-listen", r.stderr)

    @unittest.skipUnless(shutil.which("openssl"), "openssl not installed")
    def test_tls_and_cors(self):
        cert, key = os.path.join(self.work, "cert.pem"), os.path.join(self.work, "key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                        "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1",
                        "-keyout", key, "-out", cert], check=True, capture_output=True)
        server = Viabd(os.path.join(self.work, "store"), "--tls-cert", cert, "--tls-key", key,
                       "--http-allow-origin", "https://app.example", scheme="https")
        try:
            ctx = ssl.create_default_context(cafile=cert)
            r = request(server.url + "/v1/kernels", context=ctx)
            self.assertEqual((r.status, r.json()), (200, {"kernels": []}))
            self.assertEqual(r.headers["Access-Control-Allow-Origin"], "https://app.example")
            pre = request(server.url + "/v1/jobs", "OPTIONS", context=ctx)
            self.assertEqual(pre.status, 204)
            self.assertIn("Authorization", pre.headers["Access-Control-Allow-Headers"])
            # Plain HTTP to the TLS port gets no answer.
            with self.assertRaises(Exception):
                request(f"http://127.0.0.1:{server.port}/v1/kernels", timeout=5)
        finally:
            server.stop()


if __name__ == "__main__":
    unittest.main(verbosity=2)
