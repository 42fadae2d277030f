"""The typed client of viabd (docs/server.md, "Python client").

One :class:`Client` per server; its methods mirror the RPCs of ``viab.v1.KernelService``,
``viab.v1.SolveService`` and ``grpc.health.v1.Health`` the way the C++ ``viab_client`` and
``viabctl`` do: the same default address, the bearer token on every call, TLS with an optional
CA file, a deadline on unary calls (streams have none), and every failure raised as
:class:`ViabError` with the gRPC code and the server's message, which names the field at fault
(``states[0].x``, ``queries[0].tau``, ``spec: axes[0].nodes``, ...).

Metadata calls return the API's own messages (``KernelInfo``, ``Job``, ...; typed by the
generated ``.pyi`` files); value, feedback and slice answers are plain Python types.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import json
import os
import struct
import zlib
from typing import (Any, Callable, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple,
                    Union)

import grpc
from google.protobuf import json_format

from viab._health.v1 import health_pb2, health_pb2_grpc
from viab.v1 import kernel_service_pb2 as kpb
from viab.v1 import kernel_service_pb2_grpc as kgrpc
from viab.v1 import problem_pb2 as ppb
from viab.v1 import solve_service_pb2 as spb
from viab.v1 import solve_service_pb2_grpc as sgrpc

#: viabctl's and viab_client's default server address.
DEFAULT_TARGET = "127.0.0.1:50051"
#: Seconds per unary call, as viabctl's ``--timeout`` (0 or None: no deadline).
DEFAULT_TIMEOUT = 10.0
_MAX_MESSAGE = 64 << 20

# The job states (viab.v1.JobState), e.g. ``job.state == viab.SUCCEEDED``.
QUEUED = spb.QUEUED
RUNNING = spb.RUNNING
SUCCEEDED = spb.SUCCEEDED
FAILED = spb.FAILED
CANCELLED = spb.CANCELLED
_FINAL = (SUCCEEDED, FAILED, CANCELLED)

Number = Union[int, float]
StateLike = Sequence[Number]
SpecLike = Union[ppb.ProblemSpec, Mapping[str, Any], str, "os.PathLike[str]"]


class ViabError(Exception):
    """A failed call: the gRPC status code and the server's message.

    ``str(error)`` is ``"CODE: message"``, as viabctl prints it. Errors found before a call
    (a malformed spec, an unreadable CA file, a download that fails its checks) carry the
    code the C++ client gives them (INVALID_ARGUMENT, DATA_LOSS).
    """

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__(f"{code.name}: {message}")
        self.code: grpc.StatusCode = code
        self.message: str = message

    @property
    def code_name(self) -> str:
        """The code's canonical name, e.g. ``"INVALID_ARGUMENT"``."""
        return self.code.name


_CODES_BY_NUMBER = {c.value[0]: c for c in grpc.StatusCode}


def _from_rpc(e: grpc.RpcError) -> ViabError:
    code = e.code() if hasattr(e, "code") else grpc.StatusCode.UNKNOWN
    details = e.details() if hasattr(e, "details") else str(e)
    return ViabError(code or grpc.StatusCode.UNKNOWN, details or "")


def _invalid(message: str) -> ViabError:
    return ViabError(grpc.StatusCode.INVALID_ARGUMENT, message)


def _data_loss(message: str) -> ViabError:
    return ViabError(grpc.StatusCode.DATA_LOSS, message)


# --- feedback -----------------------------------------------------------------------------------

_RULES = {"PLAIN": ppb.PLAIN, "LOOKAHEAD": ppb.LOOKAHEAD, "SAFETY_FILTER": ppb.SAFETY_FILTER,
          "CERTIFIED": ppb.CERTIFIED}


@dataclasses.dataclass
class FeedbackPolicy:
    """How eqs. (12)/(13)'s ties are decided, and the safety filter (viab.v1.FeedbackPolicy).

    ``rule`` is ``"plain"``, ``"lookahead"``, ``"safety-filter"`` or ``"certified"`` (INNER
    kernels: INNER's own strategy, held for the kernel's delta) (viabctl's ``--rule``; the
    enum names ``"SAFETY_FILTER"`` etc. are accepted too). The server checks the rest and names
    the field at fault (``queries[i].policy.lookahead_s``, ...).
    """

    rule: str = "plain"
    #: s; > 0 for lookahead and safety-filter (viabctl --lookahead).
    lookahead_s: float = 0.0
    #: V units: candidates this close to eq. (12)'s min-max are ranked.
    screen_tolerance: float = 0.0
    #: V units: look-ahead ties.
    tie_tolerance: float = 0.0
    #: safety-filter: the nominal command, one value per control, in its unit;
    #: lookahead: the command the last ties go to (not with least_energy_change).
    nominal: Sequence[Number] = ()
    #: safety-filter levels (V units; None: the server's 0.02 and 0.04).
    filter_margin: Optional[float] = None
    filter_release: Optional[float] = None
    #: safety-filter: the previous answer's ``overriding`` (the hysteresis).
    overriding: bool = False
    #: One disturbance more for eq. (12) only, one value per disturbance component.
    extra_disturbance: Sequence[Number] = ()
    #: lookahead: what the look-ahead leaves tied goes to the least change of the model's
    #: energy (the reduced aircraft's h + V_K^2 / 2g).
    least_energy_change: bool = False
    #: lookahead, safety-filter: the ranking look-ahead under ``extra_disturbance`` alone.
    lookahead_extra_only: bool = False

    def to_proto(self) -> ppb.FeedbackPolicy:
        name = str(self.rule).upper().replace("-", "_")
        if name not in _RULES:
            raise _invalid(f"policy.rule '{self.rule}': expected plain, lookahead, safety-filter "
                           "or certified")
        p = ppb.FeedbackPolicy(
            rule=_RULES[name],
            lookahead_s=float(self.lookahead_s),
            screen_tolerance=float(self.screen_tolerance),
            tie_tolerance=float(self.tie_tolerance),
            nominal=[float(u) for u in self.nominal],
            overriding=bool(self.overriding),
            extra_disturbance=[float(w) for w in self.extra_disturbance],
            least_energy_change=bool(self.least_energy_change),
            lookahead_extra_only=bool(self.lookahead_extra_only),
        )
        if self.filter_margin is not None:
            p.filter_margin = float(self.filter_margin)
        if self.filter_release is not None:
            p.filter_release = float(self.filter_release)
        return p


@dataclasses.dataclass
class FeedbackQuery:
    """One state for eqs. (12)/(13) (viab.v1.FeedbackQuery).

    ``controls`` / ``disturbances``: candidate values per component (every component, in the
    model's order); None uses the kernel's own candidates. ``policy`` None is the plain rule.
    """

    x: StateLike
    #: Extrapolation step, s (> 0); viabctl's default.
    tau: float = 0.1
    controls: Optional[Sequence[Sequence[Number]]] = None
    disturbances: Optional[Sequence[Sequence[Number]]] = None
    policy: Optional[FeedbackPolicy] = None

    def to_proto(self) -> kpb.FeedbackQuery:
        q = kpb.FeedbackQuery(state=kpb.State(x=[float(v) for v in self.x]), tau=float(self.tau))
        for c in self.controls or ():
            q.controls.add(values=[float(v) for v in c])
        for d in self.disturbances or ():
            q.disturbances.add(values=[float(v) for v in d])
        if self.policy is not None:
            q.policy.CopyFrom(self.policy.to_proto())
        return q


@dataclasses.dataclass(frozen=True)
class FeedbackAnswer:
    """eqs. (12)/(13) at one state (viab.v1.FeedbackResult)."""

    #: u*(x), per control component.
    u: List[float]
    #: v*(x), per disturbance component.
    v: List[float]
    #: L^h[V](x); <= 0 is inside the kernel.
    value: float
    #: max_v L^h[V](x + tau f(x, u*, v)) (eq. 12's min-max under the plain rule).
    minmax: float
    #: max_v min_u of the same.
    maxmin: float
    #: lookahead / safety-filter: the worst value along the chosen command's look-ahead.
    lookahead_max: float
    #: Candidates within screen_tolerance of eq. (12)'s min-max.
    tied_controls: int
    #: safety-filter: the kernel's command overrides the nominal (pass it back next call).
    overriding: bool

    @staticmethod
    def from_proto(r: kpb.FeedbackResult) -> "FeedbackAnswer":
        return FeedbackAnswer(list(r.u), list(r.v), r.value, r.minmax, r.maxmin, r.lookahead_max,
                              int(r.tied_controls), bool(r.overriding))


@dataclasses.dataclass(frozen=True)
class StreamAnswer:
    """The answer to one request of :meth:`Client.feedback_stream`.

    Exactly one of ``answers`` (one per query, in order) and ``error`` is set: a bad request
    is answered with its error (the server's message names the tag and the field) and the
    stream goes on.
    """

    #: The request's tag: its index in the requests given, unless the caller gave tags.
    tag: int
    answers: Optional[List[FeedbackAnswer]]
    error: Optional["ViabError"]


# --- rollouts -----------------------------------------------------------------------------------

_WINDS = {"adversary": kpb.WIND_ADVERSARY, "vertex": kpb.WIND_HELD_VERTEX,
          "random": kpb.WIND_RANDOM_VERTICES, "none": kpb.WIND_NONE}


@dataclasses.dataclass(frozen=True)
class Rollout:
    """A flight of the kernel's model (viab.v1.RolloutResponse), one row per decision and the
    last state; every column named by the kernel's axis, control or disturbance."""

    #: The state axes' names and units, the controls' and the disturbances' names and units.
    axes: List[str]
    units: List[str]
    controls: List[str]
    disturbances: List[str]
    #: s, one per decision, then the end (the horizon, or where the box was left).
    times: List[float]
    #: states[k][i], commands[k][j], winds[k][l], values[k] (V) at times[k].
    states: List[List[float]]
    commands: List[List[float]]
    winds: List[List[float]]
    values: List[float]
    #: The decision interval flown (the kernel's delta for the certified rule).
    tau_s: float
    #: Whether, where (axis, "lower" / "upper") and when the state left the box.
    left_box: bool
    exit_axis: str
    exit_side: str
    exit_time_s: float
    decisions: int
    rk4_steps: int

    @staticmethod
    def from_proto(r: kpb.RolloutResponse) -> "Rollout":
        s = r.samples
        return Rollout([a.name for a in r.axes], [a.unit for a in r.axes],
                       [c.name for c in r.controls], [d.name for d in r.disturbances],
                       [x.time_s for x in s], [list(x.state) for x in s],
                       [list(x.command) for x in s], [list(x.wind) for x in s],
                       [x.value for x in s], r.tau_s, r.left_box, r.exit_axis, r.exit_side,
                       r.exit_time_s, int(r.decisions), int(r.rk4_steps))


# --- slices -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Slice:
    """A 2-D slice of V on the grid's nodes (viab.v1.SliceResponse)."""

    x_axis: str
    y_axis: str
    #: The node coordinates along x_axis and y_axis.
    x: List[float]
    y: List[float]
    #: values[iy * len(x) + ix].
    values: List[float]
    #: The full state used for the fixed axes (one entry per kernel axis).
    fixed: List[float]

    @property
    def rows(self) -> List[List[float]]:
        """V as rows[iy][ix]: ``matplotlib``'s ``pcolormesh(s.x, s.y, s.rows)``."""
        n = len(self.x)
        return [self.values[i * n:(i + 1) * n] for i in range(len(self.y))]

    def at(self, ix: int, iy: int) -> float:
        """V at node (x[ix], y[iy])."""
        return self.values[iy * len(self.x) + ix]


# --- kernel files -------------------------------------------------------------------------------

_USER_BLOCK = 512
_MAGIC = b"VIABCRC1"


def _check_header(header: bytes, size: int, crc: int, what: str) -> None:
    """The kernel file's checksum header (docs/kernel-format.md): magic, length, CRC-32 of
    everything after the 512-byte user block."""
    if len(header) < 20 or header[:8] != _MAGIC:
        raise _data_loss(f"{what}: no kernel checksum header (magic {_MAGIC.decode()})")
    length, expected = struct.unpack_from("<QI", header, 8)
    if length != size - _USER_BLOCK:
        raise _data_loss(f"{what}: the header says {length + _USER_BLOCK} bytes, "
                         f"the file has {size}")
    if crc != expected:
        raise _data_loss(f"{what}: checksum mismatch (CRC-32 {crc:08x}, "
                         f"the header says {expected:08x})")


def verify_kernel_file(path: Union[str, "os.PathLike[str]"]) -> int:
    """Checks a kernel file's checksum header as viabd's reader does, before any HDF5 parsing.

    Returns the file's size; raises :class:`ViabError` (DATA_LOSS) naming what is wrong.
    """
    with open(path, "rb") as f:
        header = f.read(_USER_BLOCK)
        crc, size = 0, len(header)
        while True:
            block = f.read(1 << 20)
            if not block:
                break
            crc = zlib.crc32(block, crc)
            size += len(block)
    _check_header(header, size, crc & 0xFFFFFFFF, os.fspath(path))
    return size


def _fsync_dir(path: str) -> None:
    fd = os.open(os.path.dirname(os.path.abspath(path)) or ".", os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


# --- specs --------------------------------------------------------------------------------------


def parse_spec(spec: Union[Mapping[str, Any], str], what: str = "spec") -> ppb.ProblemSpec:
    """A problem spec from its JSON form (a dict, or JSON text). Unknown fields are refused, as
    viabctl does, so that a misspelt field fails here instead of being dropped."""
    try:
        if isinstance(spec, str):
            return json_format.Parse(spec, ppb.ProblemSpec(), ignore_unknown_fields=False)
        return json_format.ParseDict(dict(spec), ppb.ProblemSpec(), ignore_unknown_fields=False)
    except json_format.ParseError as e:
        raise _invalid(f"{what}: {e}") from None


def load_spec(path: Union[str, "os.PathLike[str]"]) -> ppb.ProblemSpec:
    """A problem spec from a JSON file (examples/*.json), as ``viabctl solve SPEC.json``."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise _invalid(f"{os.fspath(path)}: {e.strerror}") from None
    return parse_spec(text, os.fspath(path))


def job_state_name(state: int) -> str:
    """``"SUCCEEDED"`` for viab.SUCCEEDED, etc."""
    return spb.JobState.Name(state)


def is_final(state: int) -> bool:
    """SUCCEEDED, FAILED or CANCELLED: the job will not change again."""
    return state in _FINAL


# --- the client ---------------------------------------------------------------------------------


class Client:
    """A connection to one viabd; thread-safe (one channel shared by every call).

    Arguments mirror viabctl's global flags:

    - ``target``: ``HOST:PORT`` (``--server``, default 127.0.0.1:50051);
    - ``token``: sent as ``authorization: Bearer TOKEN`` on every call (``--token``); None reads
      ``$VIAB_TOKEN`` as viabctl does, ``""`` sends none;
    - ``tls``: TLS (``--tls``), trusting ``tls_ca`` (a PEM file, ``--tls-ca``) or the system's
      roots;
    - ``timeout``: seconds per unary call (``--timeout``; 0 or None: none). Streams
      (``download``, ``watch_job``) have no deadline.

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, target: str = DEFAULT_TARGET, *, token: Optional[str] = None,
                 tls: bool = False, tls_ca: Union[str, "os.PathLike[str]", None] = None,
                 timeout: Optional[float] = DEFAULT_TIMEOUT,
                 options: Sequence[Tuple[str, Any]] = ()):
        if not target:
            raise _invalid("target: required (HOST:PORT)")
        if token is None:
            token = os.environ.get("VIAB_TOKEN", "")
        self.target = target
        self.timeout = timeout if timeout else None
        self._metadata: Tuple[Tuple[str, str], ...] = (
            (("authorization", "Bearer " + token),) if token else ())
        channel_options = [("grpc.max_receive_message_length", _MAX_MESSAGE),
                           ("grpc.max_send_message_length", _MAX_MESSAGE), *options]
        if tls:
            roots = None
            if tls_ca is not None:
                try:
                    with open(tls_ca, "rb") as f:
                        roots = f.read()
                except OSError as e:
                    raise _invalid(f"tls_ca: {os.fspath(tls_ca)}: {e.strerror}") from None
            creds = grpc.ssl_channel_credentials(root_certificates=roots)
            self._channel = grpc.secure_channel(target, creds, options=channel_options)
        else:
            if tls_ca is not None:
                raise _invalid("tls_ca: needs tls=True")
            self._channel = grpc.insecure_channel(target, options=channel_options)
        self._kernels = kgrpc.KernelServiceStub(self._channel)
        self._solves = sgrpc.SolveServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)

    # The channel's lifetime.
    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _unary(self, method: Any, request: Any) -> Any:
        try:
            return method(request, timeout=self.timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise _from_rpc(e) from None

    # --- health and the store -------------------------------------------------------------------

    def health(self, service: str = "") -> str:
        """``"SERVING"`` or ``"NOT_SERVING"`` for ``service`` ("" the server, or
        ``"viab.v1.KernelService"`` / ``"viab.v1.SolveService"``)."""
        r = self._unary(self._health.Check, health_pb2.HealthCheckRequest(service=service))
        return health_pb2.HealthCheckResponse.ServingStatus.Name(r.status)

    def list_kernels(self) -> List[kpb.KernelSummary]:
        """The store: name, model, dims, nodes, kernel_fraction, file_bytes per kernel."""
        return list(self._unary(self._kernels.ListKernels, kpb.ListKernelsRequest()).kernels)

    def get_kernel(self, name: str) -> kpb.KernelInfo:
        """A kernel's metadata (axes, candidates, spec, solver statistics); never the values."""
        return self._unary(self._kernels.GetKernel, kpb.GetKernelRequest(name=name))

    def delete_kernel(self, name: str) -> None:
        """Removes a kernel from the store (needs the token when the server has one)."""
        self._unary(self._kernels.DeleteKernel, kpb.DeleteKernelRequest(name=name))

    # --- queries --------------------------------------------------------------------------------

    def value(self, kernel: str, states: Sequence[StateLike]) -> List[float]:
        """L^h[V](x) for each state (every axis, in its unit and order); <= 0 is inside."""
        request = kpb.ValueRequest(kernel=kernel,
                                   states=[kpb.State(x=[float(v) for v in x]) for x in states])
        return list(self._unary(self._kernels.Value, request).values)

    def feedback(self, kernel: str, queries: Sequence[FeedbackQuery]) -> List[FeedbackAnswer]:
        """Eqs. (12)/(13) for each query: u*, v*, V, min max, max min (and the policy's
        look-ahead, ties and overriding)."""
        request = kpb.FeedbackRequest(kernel=kernel, queries=[q.to_proto() for q in queries])
        r = self._unary(self._kernels.Feedback, request)
        return [FeedbackAnswer.from_proto(x) for x in r.results]

    def feedback_stream(
        self, kernel: str,
        requests: Iterable[Union[Sequence[FeedbackQuery], Tuple[int, Sequence[FeedbackQuery]]]],
    ) -> Iterator[StreamAnswer]:
        """FeedbackStream: one long-lived call for a simulator's decisions.

        ``requests`` yields batches of queries (each sent as one request, tagged by its index)
        or ``(tag, batch)`` pairs; it may be a generator that waits for the last answer before
        it yields the next batch, as a closed loop does. Yields one :class:`StreamAnswer` per
        request, in order. A bad request's answer (a bad field, an unknown kernel) carries its
        :class:`ViabError` and the stream stays open; a failed call (the token refused, the
        server gone) raises ViabError.
        Closing the generator early cancels the call.
        """

        def outgoing() -> Iterator[kpb.FeedbackRequest]:
            for index, item in enumerate(requests):
                if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], int):
                    tag, batch = item
                else:
                    tag, batch = index, item
                yield kpb.FeedbackRequest(kernel=kernel, tag=tag,
                                          queries=[q.to_proto() for q in batch])

        call = self._kernels.FeedbackStream(outgoing(), metadata=self._metadata)
        try:
            for r in call:
                if r.HasField("error"):
                    code = _CODES_BY_NUMBER.get(r.error.code, grpc.StatusCode.UNKNOWN)
                    yield StreamAnswer(int(r.tag), None, ViabError(code, r.error.message))
                else:
                    yield StreamAnswer(int(r.tag), [FeedbackAnswer.from_proto(x) for x in r.results],
                                       None)
        except grpc.RpcError as e:
            raise _from_rpc(e) from None
        finally:
            call.cancel()

    def rollout(self, kernel: str, start: StateLike, horizon_s: float, tau_s: float = 0.1, *,
                policy: Optional[FeedbackPolicy] = None, wind: str = "adversary",
                vertex: int = 0, seed: int = 1, mean_hold_s: float = 0.0,
                max_step_s: float = 0.0) -> Rollout:
        """Flies the kernel's model from ``start`` for ``horizon_s`` (KernelService/Rollout):
        a decision every ``tau_s`` under ``policy`` (None: plain eq. 12), against ``wind``:
        ``"adversary"`` (eq. 13), ``"vertex"`` (candidate combination ``vertex`` held),
        ``"random"`` (combinations switching after Exp(``mean_hold_s``, 0: 1 s) holds, seeded)
        or ``"none"``. RK4 steps of at most ``max_step_s`` (0: 0.01 s). The server's limits
        (kernel_service.proto) bound the horizon, the decisions and the steps."""
        if wind not in _WINDS:
            raise _invalid(f"wind '{wind}': expected adversary, vertex, random or none")
        request = kpb.RolloutRequest(
            kernel=kernel, start=kpb.State(x=[float(v) for v in start]),
            horizon_s=float(horizon_s), tau_s=float(tau_s), wind=_WINDS[wind],
            vertex=int(vertex), seed=int(seed), mean_hold_s=float(mean_hold_s),
            max_step_s=float(max_step_s))
        if policy is not None:
            request.policy.CopyFrom(policy.to_proto())
        return Rollout.from_proto(self._unary(self._kernels.Rollout, request))

    def get_slice(self, kernel: str, x_axis: str, y_axis: str,
                  at: Optional[Mapping[str, Number]] = None) -> Slice:
        """V on the nodes of the (x_axis, y_axis) plane; the other axes at ``at``'s values
        (axis name -> value in its unit), unnamed ones at the node nearest their middle."""
        request = kpb.GetSliceRequest(kernel=kernel, x_axis=x_axis, y_axis=y_axis,
                                      at={k: float(v) for k, v in (at or {}).items()})
        r = self._unary(self._kernels.GetSlice, request)
        return Slice(r.x_axis, r.y_axis, list(r.x), list(r.y), list(r.values), list(r.fixed))

    def download(self, kernel: str, path: Union[str, "os.PathLike[str]"], *,
                 chunk_bytes: int = 0,
                 on_chunk: Optional[Callable[[int, int], None]] = None) -> int:
        """Writes the kernel file (HDF5, docs/kernel-format.md) to ``path``; returns its size.

        Atomic: the bytes go to ``PATH.part``, which takes the name only once the stream ended
        OK, every chunk came at its offset, the size is the announced ``total_bytes`` and the
        file's own CRC-32 header matches (DATA_LOSS otherwise); then fsync, rename, fsync of
        the directory. On any failure the ``.part`` is removed and nothing has the name.
        ``on_chunk(received, total)`` is called per chunk.
        """
        path = os.fspath(path)
        part = path + ".part"
        call = self._kernels.Download(kpb.DownloadRequest(kernel=kernel, chunk_bytes=chunk_bytes),
                                      metadata=self._metadata)
        received, total, crc, header = 0, None, 0, b""
        try:
            try:
                out = open(part, "wb")
            except OSError as e:
                raise _invalid(f"{path}: cannot write: {e.strerror}") from None
            with out:
                try:
                    for chunk in call:
                        if chunk.offset != received:
                            raise _data_loss(f"download: chunk at offset {chunk.offset}, "
                                             f"expected {received}")
                        if total is not None and chunk.total_bytes != total:
                            raise _data_loss(f"download: total_bytes changed from {total} to "
                                             f"{chunk.total_bytes}")
                        total = chunk.total_bytes
                        data = chunk.data
                        out.write(data)
                        # The header is the first 512 bytes, the CRC covers the rest.
                        if received < _USER_BLOCK:
                            header += data[:_USER_BLOCK - received]
                            crc = zlib.crc32(data[_USER_BLOCK - received:], crc)
                        else:
                            crc = zlib.crc32(data, crc)
                        received += len(data)
                        if total is not None and received > total:
                            raise _data_loss(f"download: {received} bytes, more than the "
                                             f"announced {total}")
                        if on_chunk is not None:
                            on_chunk(received, total)
                except grpc.RpcError as e:
                    raise _from_rpc(e) from None
                if total is None:
                    raise _data_loss(f"download: '{kernel}': the server sent nothing")
                if received != total:
                    raise _data_loss(f"download: got {received} of {total} bytes")
                _check_header(header, received, crc & 0xFFFFFFFF, f"download: '{kernel}'")
                out.flush()
                os.fsync(out.fileno())
            os.replace(part, path)
            _fsync_dir(path)
            return received
        except BaseException:
            call.cancel()
            try:
                os.remove(part)
            except OSError:
                pass
            raise

    # --- jobs -----------------------------------------------------------------------------------

    def submit_solve(self, spec: SpecLike, name: str = "") -> spb.Job:
        """Queues a solve (needs the token when the server has one); returns the QUEUED job.

        ``spec``: a ``ProblemSpec``, its JSON form as a dict, or the path of a JSON file
        (``str`` or ``pathlib.Path``, as ``viabctl solve SPEC.json``). ``name``: the kernel's
        store name (empty: ``job-ID``). A bad spec is refused at once (INVALID_ARGUMENT,
        ``spec: <field>: ...``; RESOURCE_EXHAUSTED over the memory budget).
        """
        if isinstance(spec, ppb.ProblemSpec):
            message = spec
        elif isinstance(spec, collections.abc.Mapping):
            message = parse_spec(spec)
        elif isinstance(spec, (str, os.PathLike)):
            message = load_spec(spec)
        else:
            raise TypeError(f"spec: a ProblemSpec, a dict or a path, not {type(spec).__name__}")
        return self._unary(self._solves.SubmitSolve,
                           spb.SubmitSolveRequest(spec=message, name=name))

    def get_job(self, job_id: str) -> spb.Job:
        return self._unary(self._solves.GetJob, spb.GetJobRequest(id=job_id))

    def list_jobs(self) -> List[spb.Job]:
        """Every job, page after page (the server answers at most a page a call)."""
        jobs: List[spb.Job] = []
        token = ""
        while True:
            page = self._unary(self._solves.ListJobs, spb.ListJobsRequest(page_token=token))
            jobs.extend(page.jobs)
            token = page.next_page_token
            if not token:
                return jobs

    def delete_job(self, job_id: str) -> None:
        """Removes a finished job from the job table (needs the token when the server has
        one); its kernel stays. FAILED_PRECONDITION for a job still queued or running."""
        self._unary(self._solves.DeleteJob, spb.DeleteJobRequest(id=job_id))

    def cancel_job(self, job_id: str) -> spb.Job:
        """Cancels a queued or running job (needs the token when the server has one);
        FAILED_PRECONDITION for a finished one."""
        return self._unary(self._solves.CancelJob, spb.CancelJobRequest(id=job_id))

    def watch_job(self, job_id: str) -> Iterator[spb.Job]:
        """Yields the job now, then on every progress change; ends after the message with a
        final state (SUCCEEDED, FAILED, CANCELLED). A job that fails is a normal end (look at
        ``job.state`` and ``job.error``); a failed call raises :class:`ViabError` (NOT_FOUND
        for an unknown id, UNAVAILABLE when the server stops). Closing the generator early
        cancels the call."""
        call = self._solves.WatchJob(spb.GetJobRequest(id=job_id), metadata=self._metadata)
        try:
            for job in call:
                yield job
        except grpc.RpcError as e:
            raise _from_rpc(e) from None
        finally:
            call.cancel()

    def wait_job(self, job_id: str,
                 on_update: Optional[Callable[[spb.Job], None]] = None) -> spb.Job:
        """Follows :meth:`watch_job` to the end; returns the last job (its final state)."""
        last = None
        for job in self.watch_job(job_id):
            if on_update is not None:
                on_update(job)
            last = job
        if last is None:
            raise ViabError(grpc.StatusCode.UNAVAILABLE, "watch: the server sent nothing")
        return last

    def solve(self, spec: SpecLike, name: str = "",
              on_update: Optional[Callable[[spb.Job], None]] = None) -> spb.Job:
        """:meth:`submit_solve`, then :meth:`wait_job` (``viabctl solve --wait``)."""
        return self.wait_job(self.submit_solve(spec, name).id, on_update)


def to_dict(message: Any) -> dict:
    """An API message (a Job, KernelInfo, ...) as viabctl --json prints it: the proto field
    names, default values included."""
    return json.loads(json_format.MessageToJson(message, preserving_proto_field_name=True,
                                                including_default_value_fields=True))
