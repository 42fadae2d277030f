#!/usr/bin/env bash
# viabd's structured logs and Prometheus metrics: a viabd with --log-format=json and
# --metrics-listen on a free port; a solve, queries (some failing); then GET /metrics must
# parse as the text exposition format (HELP/TYPE before samples, valid names and labels,
# cumulative histogram buckets) and its counters must have moved by what was done; every
# stderr line must be one JSON object with time, level, event and msg. A second start checks
# the default key=value text format. Usage: observability_test.sh VIABD VIABCTL SOURCE_DIR
set -euo pipefail
viabd=$1 viabctl=$2 src=$3
work=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$work/viabd.log" ] && cat "$work/viabd.log"; exit 1; }

start() {  # start LOG-FORMAT
  rm -f "$work/port"
  "$viabd" --store "$work/store" --listen 127.0.0.1:0 --port-file "$work/port" --threads 2 \
    --metrics-listen 127.0.0.1:0 --log-format "$1" >"$work/viabd.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
  [ -s "$work/port" ] || fail "viabd did not start"
}
ctl() { "$viabctl" --server "127.0.0.1:$(cat "$work/port")" "$@"; }

mkdir "$work/store"
start json
metrics_port=$(python3 -c '
import json, sys
for line in open(sys.argv[1]):
    o = json.loads(line)
    if o["event"] == "listening": print(o["metrics_port"])' "$work/viabd.log")
[ -n "$metrics_port" ] && [ "$metrics_port" -gt 0 ] || fail "no metrics_port in the listening line"
url="http://127.0.0.1:$metrics_port/metrics"

# A small, quick version of the example (41 x 41 nodes).
python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
for a in s["axes"]: a["nodes"] = 41
json.dump(s, open(sys.argv[2], "w"))' "$src/examples/double_integrator.json" "$work/di.json"
ctl solve "$work/di.json" --name di --wait >/dev/null || fail solve
for _ in 1 2 3; do ctl value di --at x=0 --at y=0 >/dev/null || fail value; done
ctl feedback di --at x=0.5 --at y=0.2 --tau 0.05 >/dev/null || fail feedback
ctl feedback di --at x=0.1 --at y=0.1 >/dev/null || fail feedback
ctl value nope --at x=0 --at y=0 >/dev/null 2>&1 && fail "value of a missing kernel"
ctl value di --at x=0 >/dev/null 2>&1 && fail "value with a missing axis"
[ "$(ctl health)" = SERVING ] || fail health

curl -sS -D "$work/headers" -o "$work/metrics" "$url" || fail "curl $url"
# prometheus-cpp's exposer says text/plain without a version: Prometheus reads that as the text
# format 0.0.4.
grep -qi "^content-type: text/plain" "$work/headers" || fail "content type: $(cat "$work/headers")"
[ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$metrics_port/nope")" = 404 ] || fail "404"

python3 - "$work/metrics" <<'PY' || fail "metrics check: $(cat "$work/metrics")"
import re, sys
text = open(sys.argv[1]).read()
assert text.endswith("\n"), "no final newline"
name_re = r"[a-zA-Z_:][a-zA-Z0-9_:]*"
sample_re = re.compile(r"^(" + name_re + r")(\{(" + r'[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\.)*"' +
                       r"(?:," + r'[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\.)*"' + r")*)\})? (\S+)$")
types, helps, samples = {}, {}, []
for line in text.splitlines():
    if line.startswith("# HELP "):
        _, _, name, help_text = line.split(" ", 3)
        assert re.fullmatch(name_re, name) and help_text, line
        helps[name] = help_text
    elif line.startswith("# TYPE "):
        _, _, name, t = line.split(" ")
        assert t in ("counter", "gauge", "histogram", "summary", "untyped"), line
        assert name in helps, "TYPE before HELP: " + line
        types[name] = t
    else:
        m = sample_re.match(line)
        assert m, "bad sample line: " + repr(line)
        name, labels, value = m.group(1), m.group(3) or "", float(m.group(4))
        family = re.sub(r"_(bucket|sum|count)$", "", name) if name not in types else name
        assert family in types, "sample before its TYPE: " + line
        samples.append((name, dict(re.findall(r'([a-zA-Z_]+)="((?:[^"\\]|\\.)*)"', labels)), value))

def get(name, **labels):
    return sum(v for n, l, v in samples if n == name and all(l.get(k) == x for k, x in labels.items()))

req = "viabd_grpc_requests_total"
assert types[req] == "counter"
assert get(req, method="Value", code="OK") >= 3, get(req, method="Value", code="OK")
assert get(req, method="Feedback", code="OK") >= 2
assert get(req, service="viab.v1.KernelService", code="NOT_FOUND") >= 1  # viabctl's GetKernel
assert get(req, method="SubmitSolve", code="OK") == 1
assert get(req, service="grpc.health.v1.Health", method="Check", code="OK") >= 1
h = "viabd_grpc_request_duration_seconds"
assert types[h] == "histogram"
for method in ("Value", "Feedback"):
    buckets = [(l["le"], v) for n, l, v in samples if n == h + "_bucket" and l["method"] == method]
    assert buckets and buckets[-1][0] == "+Inf", buckets
    counts = [v for _, v in buckets]
    assert counts == sorted(counts), "buckets not cumulative: %s" % buckets
    assert counts[-1] == get(h + "_count", method=method) >= 2
    assert get(h + "_sum", method=method) > 0
assert get("viabd_jobs", state="SUCCEEDED") == 1 and get("viabd_jobs", state="RUNNING") == 0
assert get("viabd_kernels_loaded") == 1
assert get("viabd_solve_iterations_total") > 0
assert get("viabd_resident_memory_bytes") > 1e6
assert types["viabd_resident_memory_bytes"] == "gauge"
print("metrics: %d families, %d samples; Value OK %d, Feedback OK %d, iterations %d, RSS %.1f MB"
      % (len(types), len(samples), get(req, method="Value", code="OK"),
         get(req, method="Feedback", code="OK"), get("viabd_solve_iterations_total"),
         get("viabd_resident_memory_bytes") / 1e6))
PY

kill -TERM "$pid"; wait "$pid" || fail "exit status $?"; pid=
python3 - "$work/viabd.log" <<'PY' || fail "json log"
import json, sys
events = []
for line in open(sys.argv[1]):
    o = json.loads(line)
    for k in ("time", "level", "event", "msg"):
        assert k in o, (k, line)
    assert o["level"] in ("debug", "info", "warn", "error"), line
    events.append(o["event"])
for e in ("listening", "job_started", "job_finished", "kernel_stored", "draining", "stopped"):
    assert e in events, (e, events)
PY

# The default: key=value text, time first.
start text
kill -TERM "$pid"; wait "$pid" || fail "exit status $?"; pid=
grep -Eq '^time=[0-9T:.-]+Z level=info event=listening msg="listening on port [0-9]+ ' "$work/viabd.log" \
  || fail "text log"
grep -vEq '^time=\S+ level=(debug|info|warn|error) event=[a-z_]+ msg=' "$work/viabd.log" \
  && fail "a line not in key=value form"
echo "observability: all checks passed"
