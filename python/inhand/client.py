"""The client: one iceoryx2 node, one client port per endpoint, requests written in
place into the loaned shared-memory sample and answers read in place."""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field
from typing import Sequence, Union

import iceoryx2 as iox

from . import _refusals as r
from . import _wire as w
from .errors import Busy, InhandError, Rejected, Timeout, Unavailable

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


#: Merge methods (`schemas/src/codes.rs`, `mod method`): wire code, default parameter
#: and the parameter's name.
METHODS = r.METHODS

_U32 = 2**32
_U64 = 2**64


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
        self._catalog: tuple[dict[str, int], dict[str, int], list[str], tuple[int, int]] | None = None
        #: Events answered busy and sent again by `report` and `demonstrate`.
        self.busy_retries = 0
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

    def _check(self, answer: ctypes.Structure, endpoint: str, sent: dict) -> None:
        """Raises what a refused answer means; the sentence is the Rust client's."""
        status = answer.header.status
        if status == r.OK:
            return
        if status in (r.INVALID_FIELD, r.CAPACITY_EXCEEDED, r.UNSUPPORTED_VERSION):
            rejection = (status, answer.header.bad_field, answer.header.bad_index)
            raise self._rejected(endpoint, sent, rejection, r.sentence(endpoint, sent, rejection, self._size()))
        if status == r.BUSY_RETRY:
            raise Busy("the daemon's learner stayed busy for the whole timeout; retry later")
        if status == r.SHUTTING_DOWN:
            self._clients = None
            raise Unavailable(self.prefix, "the daemon is shutting down")
        if status == r.STORAGE_FAILED:
            raise InhandError("the daemon could not store the event (disk full?); it was not taken")
        raise InhandError(r.bare((status, answer.header.bad_field, answer.header.bad_index)))

    @staticmethod
    def _rejected(endpoint: str, sent: dict, rejection: r.Rejection, sentence: str) -> Rejected:
        _, field, index = rejection
        name = r.FIELD_NAMES[field] if 0 <= field < len(r.FIELD_NAMES) else str(field)
        return Rejected(name, index, r.value(endpoint, sent, rejection), sentence)

    def _precheck(self, endpoint: str, sent: dict, fits: bool) -> None:
        """Refuses here what the wire cannot carry (more entries than its arrays, an
        integer that does not fit its word), with the core's sentence, as the Rust
        client's `precheck` does; everything else is the daemon's to judge."""
        if fits:
            return
        fault = r._fault(endpoint, sent, self._size())
        if fault is None:  # fits the core's rules but not a word of the wire
            raise Rejected("none", 0, None, f"a value of this {endpoint} request does not fit the wire's integers")
        rejection, sentence = fault
        raise self._rejected(endpoint, sent, rejection, sentence)

    # Names ---------------------------------------------------------------------------

    def _names(self) -> tuple[dict[str, int], dict[str, int], list[str], tuple[int, int]]:
        """The daemon's catalog: grasp slugs, object keys (class and member slugs), the
        class slugs in order, and its size (grasps, objects)."""
        if self._catalog is None:
            model = self._call("model", lambda q: None)
            self._check(model, "model", {})
            grasps = {_text(model.grasp_slugs[i]): i + 1 for i in range(model.grasp_count)}
            classes = [_text(model.object_slugs[i]) for i in range(model.object_count)]
            objects = {slug: i for i, slug in enumerate(classes)}
            for i in range(model.member_count):
                objects.setdefault(r.slugify(_text(model.members[i])), model.member_class[i])
            self._catalog = (grasps, objects, classes, (model.grasp_count, model.object_count))
        return self._catalog

    def _size(self) -> tuple[int, int]:
        return self._names()[3]

    def grasp(self, grasp: GraspLike) -> int:
        """A grasp id from an id (sent as given; the daemon judges it) or a name or
        number as text, resolved against the daemon's catalog as `inhand` resolves it."""
        if isinstance(grasp, bool) or not isinstance(grasp, (int, str)):
            raise TypeError(f"a grasp is an id (int) or a name (str), not {grasp!r}")
        if isinstance(grasp, int):
            return grasp
        slugs = self._names()[0]
        key = r.grasp_key(grasp)
        found = (key if 1 <= key <= len(slugs) else None) if isinstance(key, int) else slugs.get(key)
        if found is None:
            raise Rejected("grasp", 0, grasp, r.unknown_grasp(grasp, len(slugs)))
        return found

    def object(self, obj: ObjectLike) -> int:
        """An object class index from an index (sent as given), a class or member name,
        or `(diameter_mm, length_mm)` (classified by the daemon)."""
        if isinstance(obj, tuple):
            if len(obj) != 2:
                raise TypeError(f"an object given by its dimensions is (diameter_mm, length_mm), not {obj!r}")
            return self.classify(*obj).object
        if isinstance(obj, bool) or not isinstance(obj, (int, str)):
            raise TypeError(f"an object is a class index (int), a name (str) or (diameter_mm, length_mm), not {obj!r}")
        if isinstance(obj, int):
            return obj
        _, objects, classes, _ = self._names()
        key = r.object_key(obj)
        found = None if key is None else objects.get(key)
        if found is None:
            raise Rejected("object", 0, obj, r.unknown_object(obj, classes))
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
        """The most likely grasp sequence from `start` to `task` (a `Plan`); with
        `alternatives` k > 0, a list of up to k plans, best first.

        `exclude` lists transitions found infeasible (pairs of grasps), `avoid` grasps
        not to pass through, `horizon` the most transitions (None: the daemon's),
        `policy` "model" or "demonstrated" (the policy learned from demonstrations).
        Raises `Rejected` naming the field at fault.

        >>> client.plan("test tube", 8, "fixed-hook").value.grasps   # doctest: +SKIP
        [8, 6, 22, 2, 15]
        """
        if policy not in ("model", "demonstrated"):
            raise Rejected("policy", 0, policy, f"policy '{policy}' is not model or demonstrated")
        sent = {
            "object": self.object(object),
            "from": self.grasp(start),
            "to": self.grasp(task),
            "excluded": [(self.grasp(a), self.grasp(b)) for a, b in exclude],
            "avoided": [self.grasp(g) for g in avoid],
            "horizon": horizon,
            "alternatives": alternatives,
            "policy": policy,
        }
        words = [sent["object"], sent["from"], sent["to"], horizon or 0, alternatives, *sent["avoided"]]
        words += [g for pair in sent["excluded"] for g in pair]
        fits = (
            len(sent["excluded"]) <= r.MAX_EXCLUDED
            and len(sent["avoided"]) <= r.MAX_AVOIDED
            and 0 <= alternatives <= r.MAX_ALTERNATIVES
            and horizon != 0
            and all(isinstance(x, int) and 0 <= x < _U32 for x in words)
        )
        self._precheck("plan", sent, fits)

        def fill(q: w.WirePlanRequest) -> None:
            q.object, q.from_, q.to = sent["object"], sent["from"], sent["to"]
            q.horizon, q.alternatives = horizon or 0, alternatives
            q.policy = 1 if policy == "demonstrated" else 0
            q.excluded_count, q.avoided_count = len(sent["excluded"]), len(sent["avoided"])
            for i, (a, b) in enumerate(sent["excluded"]):
                q.excluded[i][0], q.excluded[i][1] = a, b
            for i, g in enumerate(sent["avoided"]):
                q.avoided[i] = g

        answer = self._call("plan", fill)
        self._check(answer, "plan", sent)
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
        """Ranks candidate initial grasps for `task`, best first (a list of `Ranked`).

        A candidate is a grasp, a `(grasp, quality)` or `(grasp, quality, id)` tuple, or
        an object with `grasp`, `quality` and `id` attributes (quality and id may be
        None; quality in [0, 1], id an unsigned 64-bit integer echoed back).
        `parameter` is the method's threshold (quality-first 0.5, relevance-first 0.1)
        or quality weight (weighted 0.5).

        >>> best = client.rank("pen", "tripod", [(8, 0.9, 1), (3, 0.4, 2)]).value[0]  # doctest: +SKIP
        """
        if method not in METHODS:
            raise Rejected("method", 0, method, f"method '{method}' is not one of {', '.join(METHODS)}")
        code, default, _ = METHODS[method]
        parameter = default if parameter is None else float(parameter)
        entries = []
        for i, c in enumerate(candidates):
            if isinstance(c, (int, str)):
                grasp, quality, ident = c, None, None
            elif isinstance(c, tuple):
                if not 1 <= len(c) <= 3:
                    raise TypeError(f"candidate {i}: give (grasp, quality, id), not {c!r}")
                grasp, quality, ident = (tuple(c) + (None, None))[:3]
            else:
                grasp, quality, ident = c.grasp, getattr(c, "quality", None), getattr(c, "id", None)
            if ident is not None and not (isinstance(ident, int) and 0 <= ident < _U64):
                raise Rejected("candidate.has_id", i, ident, f"candidate {i}: id {ident!r} is not an integer in 0..2^64")
            entries.append((self.grasp(grasp), None if quality is None else float(quality), ident))
        sent = {
            "object": self.object(object),
            "task": self.grasp(task),
            "method": method,
            "parameter": parameter,
            "candidates": entries,
        }
        words = [sent["object"], sent["task"], *(e[0] for e in entries)]
        fits = len(entries) <= r.MAX_CANDIDATES and all(0 <= x < _U32 for x in words)
        self._precheck("rank", sent, fits)

        def fill(q: w.WireRankRequest) -> None:
            q.object, q.task, q.method, q.parameter = sent["object"], sent["task"], code, parameter
            q.candidate_count = len(entries)
            for slot, (grasp, quality, ident) in zip(q.candidates, entries):
                slot.grasp = grasp
                slot.has_quality, slot.quality = (0, 0.0) if quality is None else (1, quality)
                slot.has_id, slot.id = (0, 0) if ident is None else (1, ident)

        answer = self._call("rank", fill)
        self._check(answer, "rank", sent)
        ranked = []
        for e in answer.ranked[: answer.count]:
            c = e.candidate
            ranked.append(
                Ranked(
                    grasp=c.grasp,
                    quality=c.quality if c.has_quality else None,
                    id=c.id if c.has_id else None,
                    selected=bool(e.selected),
                    relevance=e.relevance,
                    score=e.score,
                    plan=_plan(e.plan),
                )
            )
        return Answer(ranked, answer.header.generation)

    def demonstrate(self, object: ObjectLike, sequence: Sequence[GraspLike]) -> int:
        """Reports the grasps a person went through (the last is the task grasp);
        returns the first generation that includes it. A busy learner is retried until
        the timeout, as the Rust client does."""
        grasps = [self.grasp(g) for g in sequence]
        sent = {"object": self.object(object), "grasps": grasps}
        fits = len(grasps) <= r.MAX_PLAN_GRASPS and all(0 <= x < _U32 for x in [sent["object"], *grasps])
        self._precheck("demonstration", sent, fits)

        def fill(q: w.WireDemonstrationRequest) -> None:
            q.object, q.grasp_count = sent["object"], len(grasps)
            for i, g in enumerate(grasps):
                q.grasps[i] = g

        return self._event("demonstration", fill, sent)

    def classify(self, diameter_mm: float, length_mm: float) -> Classification:
        """The object class of a cylinder (Table 4.4's naive Bayes): the most probable
        class and the posterior of every class."""
        sent = {"diameter": float(diameter_mm), "length": float(length_mm)}

        def fill(q: w.WireClassifyRequest) -> None:
            q.diameter_mm, q.length_mm = sent["diameter"], sent["length"]

        answer = self._call("classify", fill)
        self._check(answer, "classify", sent)
        return Classification(answer.class_, list(answer.posterior[: answer.class_count]))

    def report(self, object: ObjectLike, start: GraspLike, end: GraspLike, success: bool) -> int:
        """Reports an executed transition from `start` towards `end`; returns the first
        generation that includes it. A busy learner is retried until the timeout, as
        the Rust client does."""
        sent = {"object": self.object(object), "from": self.grasp(start), "to": self.grasp(end), "success": success}
        fits = all(0 <= sent[k] < _U32 for k in ("object", "from", "to"))
        self._precheck("outcome", sent, fits)

        def fill(q: w.WireOutcomeRequest) -> None:
            q.object, q.from_, q.to, q.success = sent["object"], sent["from"], sent["to"], 1 if success else 0

        return self._event("outcome", fill, sent)

    def _event(self, endpoint: str, fill, sent: dict) -> int:
        """Sends an event, retrying while the learner is busy, until the timeout."""
        deadline = time.monotonic() + self.timeout
        while True:
            answer = self._call(endpoint, fill)
            if answer.header.status != r.BUSY_RETRY or time.monotonic() > deadline:
                self._check(answer, endpoint, sent)
                return answer.header.generation
            self.busy_retries += 1
            time.sleep(0.001)

    def model(self) -> Answer:
        """The learned transition model ([`Model`]) and its generation."""
        answer = self._call("model", lambda q: None)
        self._check(answer, "model", {})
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
        answer = self._call("stats", lambda q: None)
        self._check(answer, "stats", {})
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
