#!/usr/bin/python3
"""Consistency of the deployment files (no cluster, compose engine or systemd here to run them):
the Kubernetes objects refer to each other correctly, the probes ask services the server knows,
the ports agree with the image's entrypoint, compose's simulators wait for a healthy server, and
the systemd unit starts viabd bound to loopback. Usage: manifests_test.py SOURCE_DIR"""
import re
import sys

import yaml


def main(src):
    failures = []

    def check(cond, what):
        if not cond:
            failures.append(what)

    known = set(re.findall(r'"(viab\.v1\.\w+Service)"', open(src + "/server/services.cc").read()))
    check(known, "server/services.cc lists the services its health check knows")
    containerfile = open(src + "/deploy/container/Containerfile").read()
    check("0.0.0.0:50051" in containerfile and "EXPOSE 50051" in containerfile,
          "the image listens on 50051 and exposes it")

    objs = [d for d in yaml.safe_load_all(open(src + "/deploy/k8s/viabd.yaml")) if d]
    by_kind = {o["kind"]: o for o in objs}
    for kind in ("PersistentVolumeClaim", "Deployment", "Service"):
        check(kind in by_kind, "viabd.yaml has a " + kind)
    dep, svc, pvc = by_kind["Deployment"], by_kind["Service"], by_kind["PersistentVolumeClaim"]
    labels = dep["spec"]["template"]["metadata"]["labels"]
    check(dep["spec"]["selector"]["matchLabels"].items() <= labels.items(),
          "the Deployment's selector matches its pods")
    check(svc["spec"]["selector"].items() <= labels.items(), "the Service selects the pods")
    check(dep["spec"]["replicas"] == 1 and dep["spec"]["strategy"]["type"] == "Recreate",
          "one server per store, never two at once")
    pod = dep["spec"]["template"]["spec"]
    c = pod["containers"][0]
    port_names = {p["name"]: p["containerPort"] for p in c["ports"]}
    check(port_names.get("grpc") == 50051, "the grpc port is the image's 50051")
    for p in svc["spec"]["ports"]:
        check(p["targetPort"] in port_names, "Service port %s targets a container port" % p["name"])
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        g = c.get(probe, {}).get("grpc")
        check(g is not None, probe + " is a gRPC health probe")
        if g:
            check(g["port"] == 50051, probe + " asks the gRPC port")
            service = g.get("service", "")
            check(service == "" or service in known,
                  "%s asks service '%s' that viabd's health knows" % (probe, service))
    volumes = {v["name"]: v for v in pod["volumes"]}
    for m in c["volumeMounts"]:
        check(m["name"] in volumes, "volume mount %s has a volume" % m["name"])
    store = [m for m in c["volumeMounts"] if m["mountPath"] == "/data"]
    check(store, "the store (/data, the entrypoint's --store) is mounted")
    if store:
        claim = volumes[store[0]["name"]].get("persistentVolumeClaim", {}).get("claimName")
        check(claim == pvc["metadata"]["name"], "the store is the PersistentVolumeClaim")

    jobs = [d for d in yaml.safe_load_all(open(src + "/deploy/k8s/solve-job.yaml")) if d]
    job = [d for d in jobs if d["kind"] == "Job"]
    check(job, "solve-job.yaml has a Job")
    if job:
        cmd = " ".join(job[0]["spec"]["template"]["spec"]["containers"][0]["command"])
        check("%s:50051" % svc["metadata"]["name"] in cmd, "the Job talks to the Service")
        check(" solve " in cmd and "--wait" in cmd, "the Job submits a solve and waits for it")

    compose = yaml.safe_load(open(src + "/deploy/compose.yaml"))
    services = compose["services"]
    check("viabd" in services and "sim" in services, "compose has a server and simulators")
    check(all(p.startswith("127.0.0.1:") for p in services["viabd"]["ports"]),
          "compose publishes the server on the host's loopback only")
    check(services["sim"]["depends_on"]["viabd"]["condition"] == "service_healthy",
          "simulators wait for a healthy server")
    check("viabd:50051" in " ".join(services["sim"]["command"]), "simulators ask the server")
    check(services["sim"].get("deploy", {}).get("replicas", 1) > 1, "several simulators")

    unit = open(src + "/deploy/systemd/viabd.service").read()
    exec_start = re.search(r"^ExecStart=(.*(?:\\\n.*)*)", unit, re.M)
    check(exec_start and "viabd" in exec_start.group(1), "the unit starts viabd")
    check(exec_start and "127.0.0.1:" in exec_start.group(1), "the unit binds loopback")
    check("KillSignal=SIGTERM" in unit, "the unit stops viabd with SIGTERM (drain)")

    for f in failures:
        print("FAIL: " + f)
    print("manifests_test: %d failed" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
