"""The client: one iceoryx2 node, one client port per endpoint, requests written in
place into the loaned shared-memory sample and answers read in place."""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field
from typing import Sequence, Union

import iceoryx2 as iox

from . import _wire as w
from .errors import FIELD_NAMES, Busy, InhandError, Rejected, Timeout, Unavailable

# Status codes of the contract (`schemas/src/codes.rs`, `mod status`).
_OK, _INVALID, _CAPACITY, _VERSION, _BUSY, _SHUTTING_DOWN, _STORAGE = range(7)

GraspLike = Union[int, str]
ObjectLike = Union[int, str, tuple]


@dataclass(frozen=True)
class Plan:
    """A grasp sequence and its success probability (an unreachable task: no grasps)."""

    grasps: list[int]
    probability: float
    step_probabilities: list[float] = field(default_factory=list)

    @property
    def reachable(self) -> bool:
        """Whether the task grasp is reached within the horizon."""
        return bool(self.grasps)


@dataclass(frozen=True)
class Answer:
    """A value and the model generation it was computed on."""

    value: object
    generation: int


@dataclass(frozen=True)
class Ranked:
    """One ranked candidate: what was sent, its relevance (the success probability of
    reaching the task from it), its merged score and its plan."""

    grasp: int
    quality: float | None
    id: int | None
    selected: bool
    relevance: float
    score: float
    plan: Plan


#: Merge methods (`schemas/src/codes.rs`, `mod method`) and their default parameter.
METHODS = {"quality-first": (0, 0.5), "relevance-first": (1, 0.1), "weighted": (2, 0.5)}


@dataclass(frozen=True)
class Classification:
    """The most probable object class and the posterior of every class."""

    object: int
    posterior: list[float]


@dataclass(frozen=True)
class Stats:
    """What the daemon reports about itself."""

    generation: int
    pid: int
    uptime_s: float
    events_folded: int
    last_sequence: int
    queue_depth: int
    object_count: int
    horizon: int
    serving_mode: int


@dataclass(frozen=True)
class Model:
    """The learned transition model: `p[object][from - 1][to - 1]` is the success
    probability of the transition (the prior where nothing was learned), `attempts` and
    `successes` the trials behind it (this robot's and imported), as nested lists, or
    numpy arrays of shape (objects, 33, 33) when numpy is installed."""

    generation: int
    prior_weight: float
    horizon: int
    objects: list[str]
    grasps: list[str]
    p: object
    attempts: object
    successes: object


def _cube(flat, objects: int, grasps: int):
    n = objects * grasps * grasps
    try:
        import numpy  # optional

        return numpy.array(flat[:n]).reshape(objects, grasps, grasps)
    except ImportError:
        return [
            [list(flat[(m * grasps + i) * grasps : (m * grasps + i + 1) * grasps]) for i in range(grasps)]
            for m in range(objects)
        ]


def _plan(p: w.WirePlan) -> Plan:
    """A plan as the wire carries it (`grasp_count` grasps, one step probability per
    transition)."""
    return Plan(list(p.grasps[: p.grasp_count]), p.probability, list(p.step_p[: max(p.grasp_count - 1, 0)]))


def _text(name: ctypes.Array) -> str:
    return bytes(name).split(b"\0", 1)[0].decode("utf-8")


class Client:
    """A connection to the `inhandd` serving `prefix`.

    `wait="spin"` polls for each answer (the lowest latency; it keeps a core busy while
    waiting). `wait="event"` sleeps until the daemon notifies this client's listener
    (the request-with-events pattern of PROTOCOL.md). `wait="auto"` (the default) polls
    when the daemon spins and sleeps otherwise. Calls block until answered or `timeout`
    seconds pass. After a daemon restart the next call reconnects.
    """

    _ENDPOINTS = {
        "plan": (w.WirePlanRequest, w.WirePlanResponse),
        "classify": (w.WireClassifyRequest, w.WireClassifyResponse),
        "rank": (w.WireRankRequest, w.WireRankResponse),
        "outcome": (w.WireOutcomeRequest, w.WireOutcomeResponse),
        "demonstration": (w.WireDemonstrationRequest, w.WireDemonstrationResponse),
        "stats": (w.WireInfoRequest, w.WireStatsResponse),
        "model": (w.WireInfoRequest, w.WireModelResponse),
    }

    def __init__(self, prefix: str = "inhand", timeout: float = 2.0, wait: str = "auto") -> None:
        if wait not in ("spin", "event", "auto"):
            raise ValueError(f"wait={wait!r}: give 'spin', 'event' or 'auto'")
        if not timeout > 0:
            raise ValueError(f"timeout={timeout!r}: give a number of seconds above 0")
        self.prefix = prefix
        self.timeout = float(timeout)
        self.wait = wait
        self._sleeps = False  # this client waits on its listener
        self._daemon_spins = True  # the daemon needs no wake-up notification
        self._wake_daemon = None
        self._listener = None
        self._listener_id = (0, 0)
        self._sequence = 0
        self._clients: dict[str, object] | None = None
        self._node = None
        self._catalog: tuple[dict[str, int], dict[str, int]] | None = None
        self._connect()

    def _connect(self) -> None:
        iox.set_log_level(iox.LogLevel.Error)
        if self._node is None:
            self._node = (
                iox.NodeBuilder.new()
                .signal_handling_mode(iox.SignalHandlingMode.Disabled)
                .create(iox.ServiceType.Ipc)
            )
        clients = {}
        for name, (req, resp) in self._ENDPOINTS.items():
            try:
                service = (
                    self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/{name}"))
                    .request_response(req, resp)
                    .request_header(w.U128)
                    .enable_fire_and_forget_requests(False)
                    .max_active_requests_per_client(1)
                    .open()
                )
                clients[name] = service.client_builder().create()
            except Exception as e:  # iceoryx2 raises its own error types
                raise Unavailable(self.prefix, str(e) or type(e).__name__) from None
        self._clients = clients
        # Whatever this client's wait, a daemon that does not spin is woken after each
        # request (PROTOCOL.md, the request-with-events pattern).
        self._open_events()
        self._sleeps = False
        mode = self.stats().serving_mode
        self._daemon_spins = mode == 0
        self._sleeps = self.wait == "event" or (self.wait == "auto" and mode != 0)

    def _open_events(self) -> None:
        """The daemon's wake-up services: notify `P/wake-server` after sending, wait on
        this client's own `P/wake-client` listener, whose id goes in the user header."""
        try:
            wake_server = self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/wake-server")).event().open()
            wake_client = self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/wake-client")).event().open()
            self._wake_daemon = wake_server.notifier_builder().create()
            self._listener = wake_client.listener_builder().create()
        except Exception as e:
            raise Unavailable(self.prefix, f"wake-up services: {e}") from None
        value = self._listener.id.value
        self._listener_id = (value & (2**64 - 1), value >> 64)

    def _call(self, endpoint: str, fill) -> ctypes.Structure:
        """Sends one request of `endpoint`, filled in place by `fill`, and returns a copy
        of the answer (status checked by the caller)."""
        if self._clients is None:
            self._connect()
        req_type, resp_type = self._ENDPOINTS[endpoint]
        self._sequence += 1
        try:
            sample = self._clients[endpoint].loan_uninit()
        except Exception as e:
            self._clients = None
            raise Unavailable(self.prefix, str(e)) from None
        ctypes.memset(sample.payload_ptr, 0, ctypes.sizeof(req_type))
        request = req_type.from_address(sample.payload_ptr)
        request.header.version = w.SCHEMA_VERSION
        request.header.sequence = self._sequence
        header = w.U128.from_address(sample.user_header_ptr)
        # This client's listener, to be notified after the answer; 0: it polls.
        header.lo, header.hi = self._listener_id if self._sleeps else (0, 0)
        fill(request)
        pending = sample.assume_init().send()
        if self._wake_daemon is not None and not self._daemon_spins:
            self._wake_daemon.notify()
        deadline = time.monotonic() + self.timeout
        while True:
            # Connection first, then the answer: a server that answered and let go of
            # the request has its answer already delivered.
            connected = pending.is_connected
            response = pending.receive()
            if response is not None:
                answer = resp_type.from_buffer_copy(
                    (ctypes.c_char * ctypes.sizeof(resp_type)).from_address(response.payload_ptr)
                )
                if answer.header.sequence != self._sequence:
                    raise InhandError("the daemon answered another request (sequence mismatch)")
                return answer
            if not connected:
                self._clients = None
                raise Unavailable(self.prefix, "the daemon went away")
            left = deadline - time.monotonic()
            if left <= 0:
                raise Timeout(f"the daemon at prefix '{self.prefix}' did not answer within {self.timeout} s")
            if self._sleeps:
                # Woken by the daemon's notification; a short bound keeps a lost
                # notification (or a restart) from costing the whole timeout.
                self._listener.timed_wait(iox.Duration.from_secs_f64(min(left, 0.05)))

    def _check(self, answer: ctypes.Structure, sent: dict) -> None:
        status = answer.header.status
        if status == _OK:
            return
        if status in (_INVALID, _CAPACITY, _VERSION):
            name = FIELD_NAMES.get(answer.header.bad_field, str(answer.header.bad_field))
            index = answer.header.bad_index
            value = sent.get(name)
            if isinstance(value, (list, tuple)) and index < len(value):
                value = value[index]
            kind = {_INVALID: "invalid", _CAPACITY: "over capacity", _VERSION: "unsupported version"}[status]
            raise Rejected(name, index, value, f"the daemon refused the request: {kind} {name} ({value!r})")
        if status == _BUSY:
            raise Busy("the daemon's learner is busy; retry later")
        if status == _SHUTTING_DOWN:
            self._clients = None
            raise Unavailable(self.prefix, "the daemon is shutting down")
        if status == _STORAGE:
            raise InhandError("the daemon could not store the event (disk full?); it was not taken")
        raise InhandError(f"the daemon answered status {status}")

    # Names ---------------------------------------------------------------------------

    def _names(self) -> tuple[dict[str, int], dict[str, int]]:
        if self._catalog is None:
            model = self._call("model", lambda r: None)
            self._check(model, {})
            grasps: dict[str, int] = {}
            for i in range(model.grasp_count):
                grasps[_text(model.grasp_slugs[i])] = i + 1
                grasps[_text(model.grasp_names[i]).lower()] = i + 1
            objects: dict[str, int] = {}
            for i in range(model.object_count):
                objects[_text(model.object_slugs[i])] = i
            for i in range(model.member_count):
                objects[_text(model.members[i])] = model.member_class[i]
            self._catalog = (grasps, objects)
        return self._catalog

    def grasp(self, grasp: GraspLike) -> int:
        """A grasp id (1-33) from an id or a name as the daemon's catalog spells it."""
        if isinstance(grasp, int):
            return grasp
        key = str(grasp).strip().lower()
        if key.isdigit():
            return int(key)
        found = self._names()[0].get(key) or self._names()[0].get(key.replace(" ", "-"))
        if found is None:
            raise Rejected("grasp", 0, grasp, f"unknown grasp {grasp!r}: give an id 1-33 or a name from `inhand grasps`")
        return found

    def object(self, obj: ObjectLike) -> int:
        """An object class index from an index, a class or member name, or
        `(diameter_mm, length_mm)` (classified by the daemon)."""
        if isinstance(obj, tuple):
            return self.classify(*obj).object
        if isinstance(obj, int):
            return obj
        found = self._names()[1].get(str(obj).strip().lower())
        if found is None:
            raise Rejected("object", 0, obj, f"unknown object {obj!r}: give a class or member from `inhand objects`")
        return found

    # Calls ---------------------------------------------------------------------------

    def plan(
        self,
        object: ObjectLike,
        start: GraspLike,
        task: GraspLike,
        exclude: Sequence[tuple[GraspLike, GraspLike]] = (),
        avoid: Sequence[GraspLike] = (),
        alternatives: int = 0,
        horizon: int | None = None,
        policy: str = "model",
    ) -> Answer:
        """The most likely grasp sequence from `start` to `task` (with `alternatives` > 0,
        a list of up to that many plans, best first)."""
        sent = {
            "object": self.object(object),
            "from": self.grasp(start),
            "to": self.grasp(task),
            "excluded": [(self.grasp(a), self.grasp(b)) for a, b in exclude],
            "avoided": [self.grasp(g) for g in avoid],
            "horizon": horizon or 0,
            "alternatives": alternatives,
        }
        if policy not in ("model", "demonstrated"):
            raise Rejected("policy", 0, policy, f"policy {policy!r}: 'model' or 'demonstrated'")
        if len(sent["excluded"]) > 16 or len(sent["avoided"]) > 16:
            raise Rejected("excluded" if len(sent["excluded"]) > 16 else "avoided", 16, None, "at most 16 per request")

        def fill(r: w.WirePlanRequest) -> None:
            r.object, r.from_, r.to = sent["object"], sent["from"], sent["to"]
            r.horizon, r.alternatives = sent["horizon"], alternatives
            r.policy = 1 if policy == "demonstrated" else 0
            r.excluded_count, r.avoided_count = len(sent["excluded"]), len(sent["avoided"])
            for i, (a, b) in enumerate(sent["excluded"]):
                r.excluded[i][0], r.excluded[i][1] = a, b
            for i, g in enumerate(sent["avoided"]):
                r.avoided[i] = g

        answer = self._call("plan", fill)
        self._check(answer, sent)
        plans = [_plan(p) for p in answer.plans[: answer.plan_count]]
        value: object = plans if alternatives else plans[0]
        return Answer(value, answer.header.generation)

    def rank(
        self,
        object: ObjectLike,
        task: GraspLike,
        candidates: Sequence[object],
        method: str = "quality-first",
        parameter: float | None = None,
    ) -> Answer:
        """Ranks candidate initial grasps for `task`, best first. A candidate is a grasp,
        a `(grasp, quality)` or `(grasp, quality, id)` tuple, or an object with `grasp`,
        `quality` and `id` attributes (quality and id may be None). `parameter` is the
        method's threshold (quality-first 0.5, relevance-first 0.1) or quality weight
        (weighted 0.5)."""
        if method not in METHODS:
            raise Rejected("method", 0, method, f"method {method!r}: one of {', '.join(METHODS)}")
        code, default = METHODS[method]
        parameter = default if parameter is None else float(parameter)
        entries = []
        for c in candidates:
            if isinstance(c, (int, str)):
                entries.append((self.grasp(c), None, None))
            elif isinstance(c, tuple):
                grasp, quality, ident = (tuple(c) + (None, None))[:3]
                entries.append((self.grasp(grasp), quality, ident))
            else:
                entries.append((self.grasp(c.grasp), getattr(c, "quality", None), getattr(c, "id", None)))
        if len(entries) > 64:
            raise Rejected("candidate_count", 0, len(entries), f"{len(entries)} candidates; at most 64 per request")
        sent = {
            "object": self.object(object),
            "task": self.grasp(task),
            "parameter": parameter,
            "candidate_grasp": [e[0] for e in entries],
            "candidate_quality": [e[1] for e in entries],
            "candidate_id": [e[2] for e in entries],
        }

        def fill(r: w.WireRankRequest) -> None:
            r.object, r.task, r.method, r.parameter = sent["object"], sent["task"], code, parameter
            r.candidate_count = len(entries)
            for slot, (grasp, quality, ident) in zip(r.candidates, entries):
                slot.grasp = grasp
                slot.has_quality, slot.quality = (0, 0.0) if quality is None else (1, float(quality))
                slot.has_id, slot.id = (0, 0) if ident is None else (1, int(ident))

        answer = self._call("rank", fill)
        self._check(answer, sent)
        ranked = []
        for r in answer.ranked[: answer.count]:
            c = r.candidate
            ranked.append(
                Ranked(
                    grasp=c.grasp,
                    quality=c.quality if c.has_quality else None,
                    id=c.id if c.has_id else None,
                    selected=bool(r.selected),
                    relevance=r.relevance,
                    score=r.score,
                    plan=_plan(r.plan),
                )
            )
        return Answer(ranked, answer.header.generation)

    def demonstrate(self, object: ObjectLike, sequence: Sequence[GraspLike]) -> int:
        """Reports the grasps a person went through (the last is the task grasp);
        returns the first generation that includes it. A busy learner is retried."""
        grasps = [self.grasp(g) for g in sequence]
        if len(grasps) > 33:
            raise Rejected("grasp_count", 0, len(grasps), f"{len(grasps)} grasps; at most 33")
        sent = {"object": self.object(object), "grasps": grasps, "grasp_count": len(grasps)}

        def fill(r: w.WireDemonstrationRequest) -> None:
            r.object, r.grasp_count = sent["object"], len(grasps)
            for i, g in enumerate(grasps):
                r.grasps[i] = g

        return self._event("demonstration", fill, sent)

    def classify(self, diameter_mm: float, length_mm: float) -> Classification:
        """The object class of a cylinder (Table 4.4's naive Bayes)."""
        sent = {"diameter": diameter_mm, "length": length_mm}

        def fill(r: w.WireClassifyRequest) -> None:
            r.diameter_mm, r.length_mm = float(diameter_mm), float(length_mm)

        answer = self._call("classify", fill)
        self._check(answer, sent)
        return Classification(answer.class_, list(answer.posterior[: answer.class_count]))

    def report(self, object: ObjectLike, start: GraspLike, end: GraspLike, success: bool) -> int:
        """Reports an executed transition; returns the first generation that includes it.
        A busy learner is retried until the timeout, as the Rust client does."""
        sent = {"object": self.object(object), "from": self.grasp(start), "to": self.grasp(end), "success": success}

        def fill(r: w.WireOutcomeRequest) -> None:
            r.object, r.from_, r.to, r.success = sent["object"], sent["from"], sent["to"], 1 if success else 0

        return self._event("outcome", fill, sent)

    def _event(self, endpoint: str, fill, sent: dict) -> int:
        """Sends an event, retrying while the learner is busy, until the timeout."""
        deadline = time.monotonic() + self.timeout
        while True:
            answer = self._call(endpoint, fill)
            if answer.header.status != _BUSY or time.monotonic() > deadline:
                self._check(answer, sent)
                return answer.header.generation
            time.sleep(0.001)

    def model(self) -> Answer:
        """The learned transition model ([`Model`]) and its generation."""
        answer = self._call("model", lambda r: None)
        self._check(answer, {})
        objects, grasps = answer.object_count, answer.grasp_count
        model = Model(
            generation=answer.header.generation,
            prior_weight=answer.prior_weight,
            horizon=answer.horizon,
            objects=[_text(answer.object_slugs[i]) for i in range(objects)],
            grasps=[_text(answer.grasp_slugs[i]) for i in range(grasps)],
            p=_cube(answer.p, objects, grasps),
            attempts=_cube(answer.attempts, objects, grasps),
            successes=_cube(answer.successes, objects, grasps),
        )
        return Answer(model, answer.header.generation)

    def stats(self) -> Stats:
        """The daemon's generation, uptime, counters."""
        answer = self._call("stats", lambda r: None)
        self._check(answer, {})
        return Stats(
            generation=answer.header.generation,
            pid=answer.pid,
            uptime_s=answer.uptime_ns / 1e9,
            events_folded=answer.events_folded,
            last_sequence=answer.last_sequence,
            queue_depth=answer.queue_depth,
            object_count=answer.object_count,
            horizon=answer.horizon,
            serving_mode=answer.serving_mode,
        )
