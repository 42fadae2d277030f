# A batch solve through the service: viabctl submits the spec (from a ConfigMap) and waits;
# the kernel lands in viabd's store. The Job fails (and is retried) unless the solve SUCCEEDED.
apiVersion: v1
kind: ConfigMap
metadata:
  name: viab-spec-di
data:
  spec.json: |
    {"name": "double integrator", "model": "double_integrator",
     "axes": [{"name": "x", "unit": "m", "lower": -1, "upper": 1, "nodes": 401},
              {"name": "y", "unit": "m/s", "lower": -1, "upper": 1, "nodes": 401}],
     "controls": [{"name": "u", "unit": "m/s^2", "lower": -1, "upper": 1, "count": 2}],
     "disturbances": [{"name": "v", "unit": "m/s^2", "lower": -0.5, "upper": 0.5, "count": 2}],
     "solver": {"tolerance": 1e-6}}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: viab-solve-di
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      securityContext: {runAsUser: 65534, runAsNonRoot: true}
      containers:
        - name: solve
          image: localhost/viab:latest
          command: ["/usr/local/bin/viabctl", "--server", "viabd:50051", "solve",
                    "/spec/spec.json", "--name", "di", "--wait"]
          volumeMounts:
            - {name: spec, mountPath: /spec}
      volumes:
        - name: spec
          configMap: {name: viab-spec-di}
