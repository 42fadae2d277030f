# viabd on Kubernetes: the kernel store on a PersistentVolumeClaim, one replica (one server per
# store: viabd flocks STORE/.jobs/lock), gRPC health probes, a ClusterIP Service for gRPC and
# metrics. Image: localhost/viab:latest from deploy/container (push it to your registry).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: viab-kernels
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: viabd
  labels: {app: viabd}
spec:
  replicas: 1
  strategy:
    type: Recreate          # never two servers on one store
  selector:
    matchLabels: {app: viabd}
  template:
    metadata:
      labels: {app: viabd}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
    spec:
      terminationGracePeriodSeconds: 60   # running solves checkpoint on SIGTERM
      securityContext:
        runAsUser: 65534
        runAsGroup: 65534
        fsGroup: 65534                    # the volume becomes writable by viabd
        runAsNonRoot: true
      containers:
        - name: viabd
          image: localhost/viab:latest
          # The image's entrypoint: --store /data --listen 0.0.0.0:50051 --allow-unauthenticated
          # ...: the Service (ClusterIP) decides who reaches it. To require a token for submit,
          # cancel and delete, mount a Secret and add: args: [--token-file, /run/secrets/viab/token]
          args: []
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 8Gi}         # kernels are held in memory: size for the store
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: kernels, mountPath: /data}
          startupProbe:                   # loading a large store takes a while
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:                 # NOT_SERVING while draining: taken out of the Service
            grpc: {port: 50051, service: viab.v1.KernelService}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
      volumes:
        - name: kernels
          persistentVolumeClaim: {claimName: viab-kernels}
---
apiVersion: v1
kind: Service
metadata:
  name: viabd
spec:
  selector: {app: viabd}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
