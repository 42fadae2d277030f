"""viab: the Python client of viabd, the Viab kernel service (docs/server.md, "Python client").

    import viab
    with viab.Client("127.0.0.1:50051", token="s3cret") as c:
        job = c.solve("examples/double_integrator.json", name="di")   # SubmitSolve + WatchJob
        print(viab.job_state_name(job.state), c.value("di", [[0, 0], [0.9, 0.9]]))

The hand-written API is in viab.client (re-exported here); the gRPC stubs, generated from
proto/ at build time, are viab.v1.{problem,kernel_service,solve_service}_pb2[_grpc] and
viab._health.v1 (grpc.health.v1).
"""

from viab.client import (
    CANCELLED,
    DEFAULT_TARGET,
    DEFAULT_TIMEOUT,
    FAILED,
    QUEUED,
    RUNNING,
    SUCCEEDED,
    Client,
    FeedbackAnswer,
    FeedbackPolicy,
    FeedbackQuery,
    Rollout,
    Slice,
    StreamAnswer,
    ViabError,
    is_final,
    job_state_name,
    load_spec,
    parse_spec,
    to_dict,
    verify_kernel_file,
)
from viab.v1 import kernel_service_pb2, problem_pb2, solve_service_pb2

__all__ = [
    "CANCELLED", "DEFAULT_TARGET", "DEFAULT_TIMEOUT", "FAILED", "QUEUED", "RUNNING", "SUCCEEDED",
    "Client", "FeedbackAnswer", "FeedbackPolicy", "FeedbackQuery", "Rollout", "Slice", "StreamAnswer",
    "ViabError",
    "is_final", "job_state_name", "load_spec", "parse_spec", "to_dict", "verify_kernel_file",
    "kernel_service_pb2", "problem_pb2", "solve_service_pb2",
]
