#!/usr/bin/python3
"""The Python client (client/python, package viab) against a real viabd on loopback.

viabd starts on a free port (--listen 127.0.0.1:0 --port-file) with a token; the double
integrator is solved through the client itself (SubmitSolve + WatchJob), then every call is
checked against the kernel file the client downloads and h5py reads: Value and GetSlice at
the nodes, Feedback under each policy, the errors with their codes and fields, the token, TLS,
a job cancelled while its progress streams, and the example script writing its PNG.

Environment (set by CTest, tests/python/CMakeLists.txt): VIABD (the binary), VIAB_SOURCE_DIR,
PYTHONPATH (the built package's root). Exit 77 (skipped) only when a Python module it needs
(grpc, google.protobuf, h5py, numpy, matplotlib) is missing.
"""

import sys

try:
    import grpc  # noqa: F401
    import google.protobuf  # noqa: F401
    import h5py
    import matplotlib  # noqa: F401
    import numpy as np
except ImportError as e:
    print(f"SKIP: {e}; the Python client test needs python3-grpcio, python3-protobuf, "
          "python3-h5py, python3-numpy and python3-matplotlib (scripts/install-deps.sh)")
    sys.exit(77)

import json
import math
import os
import shutil
import signal
import struct
import subprocess
import tempfile
import time
import unittest
import zlib

# Not a skip: the package is this build's, and a failure to import it is a failure.
import viab

VIABD = os.environ.get("VIABD", "")
SOURCE = os.environ.get("VIAB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TOKEN = "s3cret"
NODES = 51


class Viabd:
    """One viabd process on a free loopback port, its log in the store."""

    def __init__(self, store, *args):
        os.makedirs(store, exist_ok=True)
        self.store = store
        port_file = os.path.join(store, ".viabd.port")
        self.log_path = os.path.join(store, ".viabd.log")
        with open(self.log_path, "ab") as log:
            self.proc = subprocess.Popen(
                [VIABD, "--store", store, "--listen", "127.0.0.1:0", "--port-file", port_file,
                 "--threads", "1", *args], stdout=log, stderr=subprocess.STDOUT)
        for _ in range(200):
            if os.path.exists(port_file) and open(port_file).read().strip():
                self.target = "127.0.0.1:" + open(port_file).read().strip()
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        raise RuntimeError("viabd did not start:\n" + self.log())

    def log(self):
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def small_spec(nodes=NODES, **solver):
    with open(os.path.join(SOURCE, "examples", "double_integrator.json")) as f:
        spec = json.load(f)
    for a in spec["axes"]:
        a["nodes"] = nodes
    spec["solver"].update(solver)
    return spec


class PythonClient(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not VIABD or not os.access(VIABD, os.X_OK):
            raise RuntimeError(f"VIABD={VIABD!r}: not an executable")
        cls.work = tempfile.mkdtemp(prefix="viab_python_client_")
        cls.server = Viabd(os.path.join(cls.work, "store"), "--token", TOKEN)
        cls.client = viab.Client(cls.server.target, token=TOKEN)
        # The kernel every test queries, solved through the client: SubmitSolve + WatchJob.
        cls.job = cls.client.submit_solve(small_spec(), name="di")
        cls.updates = list(cls.client.watch_job(cls.job.id))
        cls.h5 = os.path.join(cls.work, "di.h5")

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.stop()
        shutil.rmtree(cls.work, ignore_errors=True)

    def file_values(self):
        """The downloaded kernel as h5py reads it: (coordinates per axis, V)."""
        if not os.path.exists(self.h5):
            self.client.download("di", self.h5)
        with h5py.File(self.h5, "r") as f:
            coords = [f["axes/coordinates_%d" % i][()] for i in range(2)]
            return coords, f["value"][()]

    # --- SubmitSolve + WatchJob ---

    def test_solve_followed_to_the_end(self):
        self.assertEqual(self.job.name, "di")
        self.assertIn(self.job.state, (viab.QUEUED, viab.RUNNING))
        self.assertGreaterEqual(len(self.updates), 1)
        last = self.updates[-1]
        self.assertEqual(viab.job_state_name(last.state), "SUCCEEDED", last.error)
        self.assertTrue(viab.is_final(last.state))
        # Only the last update is final, and progress never goes back.
        self.assertFalse(any(viab.is_final(j.state) for j in self.updates[:-1]))
        its = [j.progress.iteration for j in self.updates]
        self.assertEqual(its, sorted(its))
        self.assertGreater(last.progress.iteration, 0)
        self.assertEqual(self.client.get_job(self.job.id).state, viab.SUCCEEDED)
        self.assertIn(self.job.id, [j.id for j in self.client.list_jobs()])
        self.assertEqual(viab.to_dict(last)["state"], "SUCCEEDED")

    def test_health_list_and_info(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("viab.v1.KernelService"), "SERVING")
        kernels = {k.name: k for k in self.client.list_kernels()}
        self.assertIn("di", kernels)
        self.assertEqual((kernels["di"].dims, kernels["di"].nodes), (2, NODES * NODES))
        info = self.client.get_kernel("di")
        self.assertEqual([a.name for a in info.axes], ["x", "y"])
        self.assertEqual([a.nodes for a in info.axes], [NODES, NODES])
        self.assertTrue(info.complete)
        self.assertEqual(info.model, "double_integrator")

    # --- Download ---

    def test_download_is_the_store_file_and_h5py_reads_it(self):
        path = os.path.join(self.work, "download.h5")
        progress = []
        size = self.client.download("di", path, chunk_bytes=4096,
                                    on_chunk=lambda got, total: progress.append((got, total)))
        self.assertFalse(os.path.exists(path + ".part"))
        self.assertEqual(size, os.path.getsize(path))
        self.assertEqual(size, self.client.get_kernel("di").file_bytes)
        with open(path, "rb") as a, open(os.path.join(self.server.store, "di.h5"), "rb") as b:
            self.assertEqual(a.read(), b.read())
        self.assertGreater(len(progress), 1)  # 4 KiB chunks
        self.assertEqual(progress[-1], (size, size))
        self.assertEqual(viab.verify_kernel_file(path), size)
        with h5py.File(path, "r") as f:
            self.assertEqual(f.attrs["format"].decode(), "viab.kernel")
            v = f["value"][()]
            self.assertEqual(v.shape, (NODES, NODES))
            self.assertEqual(zlib.crc32(v.astype("<f4").tobytes()) & 0xFFFFFFFF,
                             int(f["value"].attrs["crc32"]))
            self.assertEqual([n.decode() for n in f["axes/names"][()]], ["x", "y"])
            # The double integrator's kernel: a band through the origin, not the whole box.
            self.assertTrue(0.2 < float(np.mean(v <= 0)) < 0.95, float(np.mean(v <= 0)))

    def test_download_failure_leaves_nothing(self):
        path = os.path.join(self.work, "kept.h5")
        with open(path, "wb") as f:
            f.write(b"old contents")
        with self.assertRaises(viab.ViabError) as e:
            self.client.download("no_such_kernel", path)
        self.assertEqual(e.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertIn("no_such_kernel", e.exception.message)
        with open(path, "rb") as f:
            self.assertEqual(f.read(), b"old contents")
        self.assertFalse(os.path.exists(path + ".part"))

    def test_verify_kernel_file_finds_a_flipped_byte(self):
        self.file_values()
        bad = os.path.join(self.work, "flipped.h5")
        data = bytearray(open(self.h5, "rb").read())
        data[len(data) // 2] ^= 0x01
        open(bad, "wb").write(bytes(data))
        with self.assertRaises(viab.ViabError) as e:
            viab.verify_kernel_file(bad)
        self.assertEqual(e.exception.code, grpc.StatusCode.DATA_LOSS)
        self.assertIn("checksum mismatch", e.exception.message)
        # A truncated copy: the header's length disagrees.
        open(bad, "wb").write(bytes(data[: len(data) - 100]))
        with self.assertRaises(viab.ViabError) as e:
            viab.verify_kernel_file(bad)
        self.assertIn("the header says", e.exception.message)
        self.assertEqual(struct.unpack_from("<Q", data, 8)[0], len(data) - 512)

    # --- Value, GetSlice against the file ---

    def test_value_at_nodes_equals_the_file(self):
        (xs, ys), v = self.file_values()
        nodes = [(i, j) for i in range(0, NODES, 7) for j in range(0, NODES, 5)]
        got = self.client.value("di", [[xs[i], ys[j]] for i, j in nodes])
        self.assertEqual(len(got), len(nodes))
        for (i, j), value in zip(nodes, got):
            self.assertAlmostEqual(value, float(v[i, j]), delta=1e-6, msg=(i, j))
        inside, outside = self.client.value("di", [[0, 0], [0.9, 0.9]])
        self.assertLessEqual(inside, 0)
        self.assertGreater(outside, 0)

    def test_slice_equals_the_file(self):
        (xs, ys), v = self.file_values()
        s = self.client.get_slice("di", "x", "y")
        self.assertEqual((s.x_axis, s.y_axis), ("x", "y"))
        np.testing.assert_allclose(s.x, xs, atol=1e-12)
        np.testing.assert_allclose(s.y, ys, atol=1e-12)
        self.assertEqual(len(s.values), NODES * NODES)
        # values[iy * nx + ix]; the file is V[ix, iy].
        np.testing.assert_allclose(np.array(s.rows), v.T.astype(float), atol=1e-6)
        self.assertEqual(s.at(3, 40), s.rows[40][3])
        t = self.client.get_slice("di", "y", "x")
        np.testing.assert_allclose(np.array(t.rows), v.astype(float), atol=1e-6)

    # --- Feedback ---

    def test_feedback_plain_and_own_candidates(self):
        x = [0.5, 0.2]
        [a] = self.client.feedback("di", [viab.FeedbackQuery(x, tau=0.05)])
        self.assertEqual(len(a.u), 1)
        self.assertEqual(len(a.v), 1)
        self.assertIn(a.u[0], (-1.0, 1.0))
        self.assertIn(a.v[0], (-0.5, 0.5))
        self.assertAlmostEqual(a.value, self.client.value("di", [x])[0], delta=1e-12)
        self.assertLessEqual(a.maxmin, a.minmax + 1e-12)
        [b] = self.client.feedback("di", [viab.FeedbackQuery(
            x, tau=0.05, controls=[[-1, -0.25, 0.25, 1]], disturbances=[[0.0]])])
        self.assertIn(b.u[0], (-1.0, -0.25, 0.25, 1.0))
        self.assertEqual(b.v, [0.0])

    def test_composite_kernel(self):
        """A composite spec (two sub-games, docs/solver.md): solved, its parts listed, V the
        largest part value at a state's components, feedback over the whole game's controls."""
        path = os.path.join(SOURCE, "examples", "coupled_integrators_composite.json")
        job = self.client.submit_solve(path, name="composite")
        last = list(self.client.watch_job(job.id))[-1]
        self.assertEqual(viab.job_state_name(last.state), "SUCCEEDED", last.error)
        info = self.client.get_kernel("composite")
        self.assertEqual([p.model for p in info.parts],
                         ["coupled_integrators_1", "coupled_integrators_2"])
        self.assertEqual([a.name for a in info.parts[1].axes], ["x2", "y2"])
        self.assertEqual(info.stats.soundness, "inner")
        h5 = os.path.join(self.work, "composite.h5")
        self.client.download("composite", h5)
        with h5py.File(h5, "r") as f:
            parts = [(f["parts/%d/axes/coordinates_0" % i][()],
                      f["parts/%d/axes/coordinates_1" % i][()],
                      f["parts/%d/value" % i][()]) for i in range(2)]
        (x1, y1, v1), (x2, y2, v2) = parts
        nodes = [(3, 40, 17, 60), (40, 40, 40, 40), (70, 10, 5, 77)]
        got = self.client.value("composite", [[x1[a], y1[b], x2[c], y2[d]] for a, b, c, d in nodes])
        for (a, b, c, d), v in zip(nodes, got):
            self.assertAlmostEqual(v, max(v1[a, b], v2[c, d]), delta=1e-6)
        [fb] = self.client.feedback("composite", [viab.FeedbackQuery([0, 0, 0, 0], tau=0.05)])
        self.assertEqual(len(fb.u), 2)
        self.assertLessEqual(fb.value, 0)

    def test_feedback_policies(self):
        look = viab.FeedbackPolicy("lookahead", lookahead_s=0.5, screen_tolerance=0.05,
                                   tie_tolerance=0.003)
        [a] = self.client.feedback("di", [viab.FeedbackQuery([0.5, 0.2], 0.05, policy=look)])
        self.assertTrue(math.isfinite(a.lookahead_max))
        self.assertGreaterEqual(a.tied_controls, 1)
        # The safety filter: deep inside, the nominal flies; moving fast to the edge, the
        # kernel's command overrides it (u = -1, braking); with overriding passed back the
        # hysteresis keeps it until the release level.
        nominal = viab.FeedbackPolicy("safety-filter", lookahead_s=0.5, nominal=[1])
        inside, edge = self.client.feedback("di", [
            viab.FeedbackQuery([0, 0], 0.05, policy=nominal),
            viab.FeedbackQuery([0.6, 0.5], 0.05, policy=nominal)])
        self.assertEqual((inside.u, inside.overriding), ([1.0], False))
        self.assertEqual((edge.u, edge.overriding), ([-1.0], True))
        kept = viab.FeedbackPolicy("SAFETY_FILTER", lookahead_s=0.5, nominal=[1],
                                   overriding=True, filter_margin=0.02, filter_release=0.9)
        [held] = self.client.feedback("di", [viab.FeedbackQuery([0, 0], 0.05, policy=kept)])
        self.assertTrue(held.overriding)
        extra = viab.FeedbackPolicy("plain", extra_disturbance=[0.25])
        [w] = self.client.feedback("di", [viab.FeedbackQuery([0.5, 0.2], 0.05, policy=extra)])
        self.assertEqual(len(w.u), 1)
        # The ranking under the estimate alone and the energy tie-break reach the server (the
        # double integrator has no energy: that flag changes nothing there).
        met = viab.FeedbackPolicy("lookahead", lookahead_s=0.5, screen_tolerance=0.05,
                                  tie_tolerance=0.003, extra_disturbance=[0.25],
                                  lookahead_extra_only=True, least_energy_change=True)
        proto = met.to_proto()
        self.assertTrue(proto.lookahead_extra_only and proto.least_energy_change)
        [m] = self.client.feedback("di", [viab.FeedbackQuery([0.5, 0.2], 0.05, policy=met)])
        self.assertTrue(math.isfinite(m.lookahead_max))
        self.assertIn(m.v[0], (-0.5, 0.5))  # eq. (13) answers one of the game's own

    # --- Rollout ---

    def test_rollout_flies_the_model_and_names_its_columns(self):
        r = self.client.rollout("di", [0.2, -0.1], 2.0, 0.2, wind="vertex", vertex=1,
                                max_step_s=0.05)
        self.assertEqual((r.axes, r.units), (["x", "y"], ["m", "m/s"]))
        self.assertEqual((r.controls, r.disturbances), (["u"], ["v"]))
        self.assertEqual(len(r.times), 11)  # 10 decisions and the end
        self.assertEqual((r.decisions, r.rk4_steps, r.tau_s), (10, 40, 0.2))
        self.assertFalse(r.left_box)
        self.assertEqual(r.states[0], [0.2, -0.1])
        for k in range(10):
            self.assertEqual(r.winds[k], [0.5])
            dt, acc = r.times[k + 1] - r.times[k], r.commands[k][0] + r.winds[k][0]
            x, y = r.states[k]
            # RK4 is exact for a constant acceleration.
            self.assertAlmostEqual(r.states[k + 1][0], x + y * dt + acc * dt * dt / 2, delta=1e-12)
            self.assertAlmostEqual(r.states[k + 1][1], y + acc * dt, delta=1e-12)
        np.testing.assert_allclose(r.values, self.client.value("di", r.states), atol=1e-12)
        out = self.client.rollout("di", [0.9, 0.9], 2.0, 0.1)
        self.assertTrue(out.left_box)
        self.assertEqual((out.exit_axis, out.exit_side), ("x", "upper"))
        self.assertGreater(out.exit_time_s, 0.1)
        self.assertEqual(out.times[-1], out.exit_time_s)
        bad = grpc.StatusCode.INVALID_ARGUMENT
        self.assertError(bad, "horizon_s", self.client.rollout, "di", [0, 0], 1e6)
        self.assertError(bad, "wind", self.client.rollout, "di", [0, 0], 1.0, wind="gale")
        self.assertError(bad, "start", self.client.rollout, "di", [0, 0, 0], 1.0)
        self.assertError(grpc.StatusCode.FAILED_PRECONDITION, "INNER", self.client.rollout, "di",
                         [0, 0], 1.0, policy=viab.FeedbackPolicy("certified"))
        self.assertEqual(self.client.health(), "SERVING")

    def test_feedback_stream_answers_a_bad_request_and_goes_on(self):
        good = [viab.FeedbackQuery([0.5, 0.2], tau=0.05), viab.FeedbackQuery([0, 0], tau=0.05)]
        bad = [viab.FeedbackQuery([0.5, 0.2], tau=-1)]
        answers = list(self.client.feedback_stream("di", [good, bad, (41, good)]))
        self.assertEqual([a.tag for a in answers], [0, 1, 41])
        unary = self.client.feedback("di", good)
        self.assertIsNone(answers[0].error)
        self.assertEqual(answers[0].answers, unary)
        self.assertIsNone(answers[1].answers)
        self.assertEqual(answers[1].error.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("tau", answers[1].error.message)
        self.assertIn("1", answers[1].error.message)
        self.assertEqual(answers[2].answers, unary)
        # An unknown kernel is the request's error too: the stream serves other kernels.
        [unknown] = list(self.client.feedback_stream("no_such_kernel", [good]))
        self.assertEqual(unknown.error.code, grpc.StatusCode.NOT_FOUND)

    # --- errors: the code and the field ---

    def assertError(self, code, field, fn, *args, **kwargs):
        with self.assertRaises(viab.ViabError) as e:
            fn(*args, **kwargs)
        self.assertEqual(e.exception.code, code, str(e.exception))
        self.assertIn(field, e.exception.message)
        self.assertTrue(str(e.exception).startswith(code.name + ": "), str(e.exception))
        return e.exception

    def test_errors_name_the_field(self):
        bad = grpc.StatusCode.INVALID_ARGUMENT
        c = self.client
        self.assertError(bad, "states[0].x", c.value, "di", [[0, 0, 0]])
        self.assertError(bad, "states[1].x[1]", c.value, "di", [[0, 0], [0, float("nan")]])
        self.assertError(bad, "states", c.value, "di", [])
        self.assertError(bad, "queries[0].tau", c.feedback, "di", [viab.FeedbackQuery([0, 0], 0)])
        self.assertError(bad, "policy.lookahead", c.feedback, "di",
                         [viab.FeedbackQuery([0, 0], 0.05, policy=viab.FeedbackPolicy("lookahead"))])
        self.assertError(bad, "policy.rule", c.feedback, "di",
                         [viab.FeedbackQuery([0, 0], 0.05, policy=viab.FeedbackPolicy("greedy"))])
        self.assertError(bad, "z", c.get_slice, "di", "x", "z")
        self.assertError(grpc.StatusCode.NOT_FOUND, "nope", c.value, "nope", [[0, 0]])
        self.assertError(grpc.StatusCode.NOT_FOUND, "nope", c.get_kernel, "nope")
        self.assertError(grpc.StatusCode.NOT_FOUND, "9999", lambda: list(c.watch_job("9999")))
        self.assertError(grpc.StatusCode.FAILED_PRECONDITION, "SUCCEEDED", c.cancel_job,
                         self.job.id)
        spec = small_spec()
        spec["axes"][0]["nodes"] = 1
        self.assertError(bad, "axes[0].nodes", c.submit_solve, spec, "bad")
        spec = small_spec()
        spec["model"] = "no_such_model"
        self.assertError(bad, "no_such_model", c.submit_solve, spec, "bad")
        spec = small_spec()
        spec["axes"][0]["nodez"] = 3
        self.assertError(bad, "nodez", c.submit_solve, spec, "bad")
        self.assertError(bad, "missing.json", c.submit_solve, os.path.join(self.work,
                                                                           "missing.json"))
        # The server serves on after all of them.
        self.assertEqual(c.health(), "SERVING")

    def test_token(self):
        unauth = grpc.StatusCode.UNAUTHENTICATED
        for token in ("", "wrong"):
            with viab.Client(self.server.target, token=token) as c:
                self.assertError(unauth, "", c.submit_solve, small_spec(), "x")
                self.assertError(unauth, "", c.delete_kernel, "di")
                self.assertError(unauth, "", c.cancel_job, self.job.id)
                self.assertLessEqual(c.value("di", [[0, 0]])[0], 0)  # queries stay open
        # token=None reads $VIAB_TOKEN, as viabctl does: past the token check, the name is
        # what fails.
        os.environ["VIAB_TOKEN"] = TOKEN
        try:
            with viab.Client(self.server.target) as c:
                self.assertError(grpc.StatusCode.NOT_FOUND, "nope", c.delete_kernel, "nope")
        finally:
            del os.environ["VIAB_TOKEN"]

    # --- WatchJob on a running job, cancelled ---

    def test_watch_a_running_job_and_cancel_it(self):
        job = self.client.submit_solve(small_spec(nodes=801, tolerance=1e-12), name="big")
        states, cancelled = [], False
        for j in self.client.watch_job(job.id):
            states.append(j.state)
            if j.state == viab.RUNNING and j.progress.iteration > 0 and not cancelled:
                self.assertEqual(self.client.cancel_job(job.id).id, job.id)
                cancelled = True
        self.assertTrue(cancelled, [viab.job_state_name(s) for s in states])
        self.assertEqual(states[-1], viab.CANCELLED)
        self.assertNotIn("big", [k.name for k in self.client.list_kernels()])
        # A watch closed early cancels its call; the client goes on.
        g = self.client.watch_job(job.id)
        self.assertEqual(next(g).state, viab.CANCELLED)
        g.close()
        self.assertEqual(self.client.health(), "SERVING")
        # A finished job can be deleted (its row and files; issue 26), then it is unknown.
        self.client.delete_job(job.id)
        self.assertError(grpc.StatusCode.NOT_FOUND, job.id, self.client.get_job, job.id)
        self.assertNotIn(job.id, [j.id for j in self.client.list_jobs()])

    # --- TLS ---

    @unittest.skipUnless(shutil.which("openssl"), "openssl not installed")
    def test_tls(self):
        d = os.path.join(self.work, "tls")
        os.makedirs(d)
        cert, key = os.path.join(d, "cert.pem"), os.path.join(d, "key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                        "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1",
                        "-keyout", key, "-out", cert], check=True, capture_output=True)
        server = Viabd(os.path.join(d, "store"), "--tls-cert", cert, "--tls-key", key)
        try:
            with viab.Client(server.target, tls=True, tls_ca=cert) as c:
                self.assertEqual(c.health(), "SERVING")
                self.assertEqual(c.list_kernels(), [])
            with viab.Client(server.target, timeout=2) as plain:
                self.assertError(grpc.StatusCode.UNAVAILABLE, "", plain.health)
        finally:
            server.stop()
        self.assertError(grpc.StatusCode.INVALID_ARGUMENT, "tls_ca", viab.Client,
                         server.target, tls_ca=cert)
        self.assertError(grpc.StatusCode.INVALID_ARGUMENT, "nowhere.pem", viab.Client,
                         server.target, tls=True, tls_ca=os.path.join(d, "nowhere.pem"))

    # --- the example ---

    def test_example_plots_a_slice(self):
        script = os.path.join(SOURCE, "client", "python", "examples", "plot_slice.py")
        png = os.path.join(self.work, "slice.png")
        kept = os.path.join(self.work, "example.h5")
        r = subprocess.run([sys.executable, script, "di", "--x", "x", "--y", "y", "-o", png,
                            "--keep", kept, "--server", self.server.target],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("written " + png, r.stdout)
        with open(png, "rb") as f:
            head = f.read(24)
        self.assertEqual(head[:8], b"\x89PNG\r\n\x1a\n")
        self.assertEqual(struct.unpack(">II", head[16:24]), (600, 500))
        self.assertGreater(os.path.getsize(png), 10000)
        self.assertEqual(viab.verify_kernel_file(kept), os.path.getsize(kept))
        r = subprocess.run([sys.executable, script, "nope", "--x", "x", "--y", "y", "-o", png,
                            "--server", self.server.target],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 1)
        self.assertIn("NOT_FOUND", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
