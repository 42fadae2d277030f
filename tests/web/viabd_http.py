"""A real viabd on loopback with its HTTP listener, for the HTTP API and browser tests.

Both ports are free ones (--listen 127.0.0.1:0 --http-listen 127.0.0.1:0), read from the port
files; requests go through urllib only (Python's standard library).
"""

import json
import os
import signal
import subprocess
import time
import urllib.error
import urllib.request

SOURCE = os.environ.get("VIAB_SOURCE_DIR",
                        os.path.join(os.path.dirname(__file__), "..", ".."))


def read(path):
    with open(path) as f:
        return f.read()


class Viabd:
    """One viabd process; `url` is its HTTP root (http://127.0.0.1:PORT)."""

    def __init__(self, store, *args, scheme="http"):
        os.makedirs(store, exist_ok=True)
        self.store = store
        port_file = os.path.join(store, ".viabd.port")
        http_port_file = os.path.join(store, ".viabd.http-port")
        for f in (port_file, http_port_file):
            if os.path.exists(f):
                os.remove(f)
        self.log_path = os.path.join(store, ".viabd.log")
        with open(self.log_path, "ab") as log:
            self.proc = subprocess.Popen(
                [os.environ["VIABD"], "--store", store, "--listen", "127.0.0.1:0", "--port-file", port_file,
                 "--http-listen", "127.0.0.1:0", "--http-port-file", http_port_file,
                 "--threads", "1", *args], stdout=log, stderr=subprocess.STDOUT)
        for _ in range(400):
            # The HTTP port file is written before the gRPC one.
            if os.path.exists(port_file) and read(port_file).strip():
                self.port = int(read(http_port_file))
                self.grpc_port = int(read(port_file))
                self.url = f"{scheme}://127.0.0.1:{self.port}"
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        raise RuntimeError("viabd did not start:\n" + self.log())

    def log(self):
        return read(self.log_path)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class Response:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def json(self):
        return json.loads(self.body)


def request(url, method="GET", body=None, headers=None, token=None, timeout=30, context=None):
    """One HTTP request; a Response whatever the status (urllib raises on >= 400)."""
    h = dict(headers or {})
    data = None
    if body is not None:
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        h.setdefault("Content-Type", "application/json")
    elif method == "POST":
        h.setdefault("Content-Type", "application/json")
    if token is not None:
        h["Authorization"] = "Bearer " + token
    req = urllib.request.Request(url, data=data, method=method, headers=h)
    try:
        with urllib.request.urlopen(req, timeout=timeout, context=context) as r:
            return Response(r.status, r.headers, r.read())
    except urllib.error.HTTPError as e:
        return Response(e.code, e.headers, e.read())


def example_spec(name):
    with open(os.path.join(SOURCE, "examples", name)) as f:
        return json.load(f)


def solve(server, spec, name, token=None, timeout=120):
    """Submits `spec` as kernel `name` and waits (GET /v1/jobs/{id}) until it ends; the job."""
    r = request(server.url + "/v1/jobs", "POST", {"spec": spec, "name": name}, token=token)
    if r.status != 200:
        raise RuntimeError(f"submit {name}: HTTP {r.status}: {r.body!r}")
    job = r.json()
    deadline = time.time() + timeout
    while time.time() < deadline:
        job = request(server.url + "/v1/jobs/" + job["id"]).json()
        if job["state"] in ("SUCCEEDED", "FAILED", "CANCELLED"):
            return job
        time.sleep(0.1)
    raise RuntimeError(f"job {job['id']} did not end: {job}")


def small_7d_spec(nodes=3):
    """The reduced aircraft's small spec on `nodes` nodes per axis: a 7-D kernel in seconds."""
    spec = example_spec("reduced_aircraft_small.json")
    for a in spec["axes"]:
        a["nodes"] = nodes
    spec["name"] = f"7-D test kernel, {nodes} nodes per axis"
    return spec
