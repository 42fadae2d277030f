# A kernel server and several simulators on one host (podman-compose or docker compose).
# The image is the one of deploy/container (build it first, see docs/deployment.md). The
# simulators fly against the server's kernel named "demo" (solve it once with viabctl, or put
# a kernel file into the volume).
name: viab
services:
  viabd:
    image: localhost/viab:latest
    init: true
    ports:
      - "127.0.0.1:50051:50051"   # gRPC, loopback only on the host
      - "127.0.0.1:9464:9464"     # Prometheus metrics
    volumes:
      - kernels:/data
    mem_limit: 4g
    ulimits:
      nofile: {soft: 1024, hard: 4096}
      nproc: {soft: 1024, hard: 1024}
    stop_signal: SIGTERM
    stop_grace_period: 60s        # running solves checkpoint before exiting
    healthcheck:
      test: ["CMD", "/usr/local/bin/viabctl", "--server", "127.0.0.1:50051", "health"]
      interval: 10s
      timeout: 3s
      retries: 3
  sim:
    image: localhost/viab:latest
    entrypoint: ["/usr/local/bin/viabsim"]
    command: ["--server", "viabd:50051", "--kernel", "demo", "-o", "/tmp/flight", "--quiet"]
    depends_on:
      viabd: {condition: service_healthy}
    deploy:
      replicas: 4                 # four simulators against one server
    init: true
    mem_limit: 512m
volumes:
  kernels: {}
