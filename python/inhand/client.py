"""The client: one iceoryx2 node, one client port per endpoint, requests written in
place into the loaned shared-memory sample and answers read in place."""

from __future__ import annotations

import ctypes
import operator
import struct
import time
from typing import Optional, Sequence

import iceoryx2 as iox

from . import _refusals as r
from . import _views as v
from . import _wire as w
from . import cloud
from .actions import MAX_SEQUENCE_ACTIONS, action_codes
from .poses import POSE_CLASSES, pose_number
from ._catalog import CatalogNames, GraspLike, ObjectLike, _nothing
from ._exports import ExportCalls
from .errors import Busy, InhandError, Rejected, Timeout, Unavailable
from .policies import Policies
from .updates import ModelUpdates
from .results import Answer, Classification, CloudFit, Plan, Ranked, Stats



#: Merge methods (`schemas/src/codes.rs`, `mod method`): wire code, default parameter
#: and the parameter's name.
METHODS = r.METHODS

_U32 = 2**32
_U64 = 2**64
_CANDIDATE_SIZE = v.CANDIDATE.size


class _NotPlain(Exception):
    """A ranking's candidates are not all (grasp id, quality, id) tuples."""


class Client(ExportCalls, CatalogNames):
    """A connection to the `inhandd` serving `prefix`.

    `wait="spin"` polls for each answer (the lowest latency; it keeps a core busy while
    waiting). `wait="event"` sleeps until the daemon notifies this client's listener
    (the request-with-events pattern of PROTOCOL.md). `wait="auto"` (the default) polls
    when the daemon spins and sleeps otherwise. Calls block until answered or `timeout`
    seconds pass. After a daemon restart the next call reconnects.

    Errors: `Unavailable` (no daemon on the prefix; says how to start one), `Rejected`
    (the field, entry and value at fault, in the Rust client's words), `Busy` (the
    learner stayed full for the whole timeout), `Timeout`. `busy_retries` counts the
    events sent again because the learner was busy.

    One client is one iceoryx2 node; use it from one thread at a time.
    """

    #: The endpoints opened at connect: the request thread's and its events' (the
    #: others, served by the daemon's worker and maintenance threads or by a bridge,
    #: are opened on first use), from the contract's endpoint list.
    _AT_CONNECT = tuple(name for name, e in w.ENDPOINTS.items() if e.runs in ("request-thread", "learner"))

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
        # Notifiers of the daemon threads that never spin, by event service.
        self._wakes: dict[str, object] = {}
        self._listener = None
        self._listener_id = (0, 0)
        self._sequence = 0
        self._clients: dict[str, object] | None = None
        # Per endpoint: the request and response as byte arrays (made once; a ctypes
        # array type per call would cost more than the call) and the response type.
        self._buffers = {
            name: (ctypes.c_char * ctypes.sizeof(e.request), ctypes.c_char * ctypes.sizeof(e.response), e.response)
            for name, e in w.ENDPOINTS.items()
        }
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
        for name in self._AT_CONNECT:
            clients[name] = self._open_port(name)
        self._clients = clients
        # Whatever this client's wait, a daemon that does not spin is woken after each
        # request (PROTOCOL.md, the request-with-events pattern).
        self._open_events()
        self._sleeps = False
        mode = self.stats().serving_mode
        self._daemon_spins = mode == 0
        self._sleeps = self.wait == "event" or (self.wait == "auto" and mode != 0)

    def _open_port(self, name: str):
        """The client port of endpoint `name`."""
        e = w.ENDPOINTS[name]
        try:
            service = (
                self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/{name}"))
                .request_response(e.request, e.response)
                .request_header(w.U128)
                .enable_fire_and_forget_requests(False)
                .max_active_requests_per_client(1)
                .open()
            )
            return service.client_builder().create()
        except Exception as err:  # iceoryx2 raises its own error types
            if name == "fleet":
                raise Unavailable(
                    self.prefix, "no fleet bridge serves this prefix: start `inhand-bridge` beside the daemon"
                ) from None
            raise Unavailable(self.prefix, str(err) or type(err).__name__) from None

    def _open_events(self) -> None:
        """The daemon's wake-up services: notify `P/wake-server` after sending (unless
        the daemon spins), wait on this client's own `P/wake-client` listener, whose id
        goes in the user header. The worker's and maintenance thread's services are
        opened with their first request."""
        try:
            wake_server = self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/wake-server")).event().open()
            wake_client = self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/wake-client")).event().open()
            self._wake_daemon = wake_server.notifier_builder().create()
            self._listener = wake_client.listener_builder().create()
        except Exception as e:
            raise Unavailable(self.prefix, f"wake-up services: {e}") from None
        self._wakes = {}
        value = self._listener.id.value
        self._listener_id = (value & (2**64 - 1), value >> 64)

    def _wake(self, endpoint: str) -> None:
        """Wakes the daemon thread serving `endpoint` after a request was sent."""
        wake = w.ENDPOINTS[endpoint].wake
        if wake == "wake-server":
            if self._wake_daemon is not None and not self._daemon_spins:
                self._wake_daemon.notify()
        elif wake is not None:
            notifier = self._wakes.get(wake)
            if notifier is None:
                try:
                    service = self._node.service_builder(iox.ServiceName.new(f"{self.prefix}/{wake}")).event().open()
                    notifier = self._wakes[wake] = service.notifier_builder().create()
                except Exception as e:
                    raise Unavailable(self.prefix, f"{wake}: {e}") from None
            notifier.notify()

    def _call(self, endpoint: str, fill, read=None) -> tuple[tuple, object]:
        """Sends one request of `endpoint`, written in place in the loaned sample by
        `fill(memory)`, and returns the answer's header (sequence, generation, status,
        bad_field, bad_index) and, when it is OK, `read(memory)` of the answer in place
        (by default a copy of the whole response structure)."""
        pending, sequence, sleeps = self._send(endpoint, fill)
        runs = w.ENDPOINTS[endpoint].runs
        deadline = time.monotonic() + self.timeout
        while True:
            answered = self._receive(endpoint, pending, sequence, read)
            if answered is not None:
                return answered
            left = deadline - time.monotonic()
            if left <= 0:
                raise Timeout(f"the daemon at prefix '{self.prefix}' did not answer within {self.timeout} s")
            if sleeps:
                # Woken by the daemon's notification; a short bound keeps a lost
                # notification (or a restart) from costing the whole timeout.
                # A bridge wakes nobody: look again within a millisecond.
                self._listener.timed_wait(iox.Duration.from_secs_f64(min(left, 0.001 if runs == "bridge" else 0.05)))

    def _send(self, endpoint: str, fill):
        """Sends one request of `endpoint` without waiting: (pending answer, its
        sequence, whether to sleep for it)."""
        if self._clients is None:
            self._connect()
        request_bytes, _, _ = self._buffers[endpoint]
        self._sequence += 1
        if endpoint not in self._clients:
            self._clients[endpoint] = self._open_port(endpoint)
        try:
            sample = self._clients[endpoint].loan_uninit()
        except Exception as e:
            self._clients = None
            raise Unavailable(self.prefix, str(e)) from None
        mem = request_bytes.from_address(sample.payload_ptr)
        ctypes.memset(mem, 0, ctypes.sizeof(mem))
        v.REQUEST_HEADER.pack_into(mem, 0, w.SCHEMA_VERSION, 0, self._sequence)
        header = w.U128.from_address(sample.user_header_ptr)
        # A worker's or maintenance thread's answer takes milliseconds: sleep for it
        # whatever the daemon's mode.
        runs = w.ENDPOINTS[endpoint].runs
        sleeps = self._sleeps or runs not in ("request-thread", "learner")
        # This client's listener, to be notified after the answer; 0: it polls.
        header.lo, header.hi = self._listener_id if sleeps else (0, 0)
        fill(mem)
        pending = sample.assume_init().send()
        self._wake(endpoint)
        return pending, self._sequence, sleeps

    def _receive(self, endpoint: str, pending, sequence: int, read=None):
        """The answer to a request sent with `_send`, if it came: (header, value) as
        `_call` returns them; None while it has not."""
        # Connection first, then the answer: a server that answered and let go of
        # the request has its answer already delivered.
        connected = pending.is_connected
        response = pending.receive()
        if response is not None:
            _, response_bytes, response_type = self._buffers[endpoint]
            # Read in place while `response` holds the sample.
            answer = response_bytes.from_address(response.payload_ptr)
            head = v.RESPONSE_HEADER.unpack_from(answer, 0)
            if head[0] != sequence:
                raise InhandError("the daemon answered another request (sequence mismatch)")
            if head[2] != r.OK:
                return head, None
            try:
                return head, (read(answer) if read else response_type.from_buffer_copy(answer))
            except v.Malformed as e:
                raise InhandError(f"malformed response from the daemon: {e}") from None
        if not connected:
            self._clients = None
            raise Unavailable(self.prefix, "the daemon went away")
        return None

    def _check(self, head: tuple, endpoint: str, sent: dict) -> None:
        """Raises what a refused answer means; the sentence is the Rust client's."""
        _, _, status, bad_field, bad_index = head
        if status == r.OK:
            return
        if status in (r.INVALID_FIELD, r.CAPACITY_EXCEEDED, r.UNSUPPORTED_VERSION):
            rejection = (status, bad_field, bad_index)
            raise self._rejected(endpoint, sent, rejection, r.sentence(endpoint, sent, rejection, self._size()))
        if status == r.BUSY_RETRY:
            raise Busy("the daemon's learner stayed busy for the whole timeout; retry later")
        if status == r.SHUTTING_DOWN:
            self._clients = None
            raise Unavailable(self.prefix, "the daemon is shutting down")
        if status == r.STORAGE_FAILED:
            raise InhandError("the daemon could not store the event (disk full?); it was not taken")
        raise InhandError(r.bare((status, bad_field, bad_index)))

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

    # Calls ---------------------------------------------------------------------------

    def policies(self, timeout: float | None = None) -> Policies:
        """A view of the daemon's policy tables in shared memory: `view.plan(object,
        start, task)` answers what `plan` answers without a request (`Policies`)."""
        if self._clients is None:
            self._connect()
        return Policies(self, self.timeout if timeout is None else timeout)

    def subscribe_updates(self) -> "ModelUpdates":
        """The daemon's announcements of new model generations (`ModelUpdates`):
        `updates.next(timeout)` returns a `ModelUpdate` (which classes changed, events
        folded, fingerprint) or None."""
        if self._clients is None:
            self._connect()
        return ModelUpdates(self)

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

        excluded, avoided = sent["excluded"], sent["avoided"]

        def fill(mem) -> None:
            v.PLAN_REQUEST.pack_into(
                mem, v.PLAN_REQUEST_AT, sent["object"], sent["from"], sent["to"], horizon or 0, alternatives,
                len(excluded), len(avoided), 1 if policy == "demonstrated" else 0,
            )
            if excluded or avoided:
                q = w.WirePlanRequest.from_buffer(mem)
                for i, (a, b) in enumerate(excluded):
                    q.excluded[i][0], q.excluded[i][1] = a, b
                for i, g in enumerate(avoided):
                    q.avoided[i] = g

        head, found = self._call("plan", fill, v.plans)
        self._check(head, "plan", sent)
        plans = found
        if not alternatives and len(plans) != 1:
            raise InhandError(f"malformed response from the daemon: {len(plans)} plans for one query")
        return Answer(plans if alternatives else plans[0], head[1])

    def plan_posed(
        self,
        object: ObjectLike,
        start: GraspLike,
        task: GraspLike,
        start_pose: int | None = None,
        task_pose: int | None = None,
        exclude: Sequence[tuple[GraspLike, GraspLike]] = (),
        avoid: Sequence[GraspLike] = (),
        avoid_states: Sequence[tuple[GraspLike, int]] = (),
        horizon: int | None = None,
        policy: str = "model",
        alternatives: int = 0,
    ) -> Answer:
        """The most likely sequence over grasps and hand-object poses (a `PosedPlan`)
        from `start` in `start_pose` (None: the object class's default pose) to `task`
        in `task_pose` (None: any pose); with `policy="demonstrated"`, the demonstrated
        policy's walk (the grasp demonstrations counted in every pose); with
        `alternatives` k > 0, a list of up to k distinct posed sequences, best first
        (the daemon searches them on a thread of its own: milliseconds at 792 states).

        Poses are numbered from 1 in the order the object's pose classes are listed
        (for a cylinder: 1 across+, 2 across-, 3 along+, 4 along-, 5 normal+, 6
        normal-; `inhand --json plan --from 8@along+ ...` prints the list as
        `"poses"`). `exclude` and `avoid` apply to grasps in every pose;
        `avoid_states` lists `(grasp, pose)` states not to pass through. The daemon
        solves a task on its first query and keeps it. Raises `Rejected` naming the
        field at fault, in the Rust client's words.

        >>> client.plan_posed("pen", 14, 14, start_pose=3, task_pose=1).value.actions   # doctest: +SKIP
        [['rotate-y']]
        """
        if policy not in ("model", "demonstrated"):
            raise Rejected("policy", 0, policy, f"policy '{policy}' is not model or demonstrated")
        if alternatives and policy == "demonstrated":
            raise Rejected(
                "alternatives", 0, alternatives,
                "alternatives rank the model's sequences; the demonstrated policy gives one walk (use policy=\"model\")",
            )
        obj = self.object(object)
        slug = self._class_slug(obj)
        if start_pose is not None:
            start_pose = pose_number(slug, start_pose, "start_pose")
        if task_pose is not None:
            task_pose = pose_number(slug, task_pose, "task_pose")
        sent = {
            "object": obj,
            "from": self.grasp(start),
            "to": self.grasp(task),
            "from_pose": start_pose,
            "to_pose": task_pose,
            "excluded": [(self.grasp(a), self.grasp(b)) for a, b in exclude],
            "avoided": [self.grasp(g) for g in avoid],
            "avoided_states": [(self.grasp(g), pose_number(slug, p, "avoided state")) for g, p in avoid_states],
            "horizon": horizon,
            "alternatives": alternatives,
        }
        endpoint = "posed-alternatives" if alternatives else "posed-plan"
        poses = [p for p in (start_pose, task_pose) if p is not None]
        words = [sent["object"], sent["from"], sent["to"], horizon or 0, alternatives, *sent["avoided"], *poses]
        words += [g for pair in sent["excluded"] for g in pair]
        words += [x for pair in sent["avoided_states"] for x in pair]
        fits = (
            len(sent["excluded"]) <= r.MAX_EXCLUDED
            and len(sent["avoided"]) <= r.MAX_AVOIDED
            and len(sent["avoided_states"]) <= r.MAX_AVOIDED
            and 0 <= alternatives <= r.MAX_ALTERNATIVES
            and horizon != 0
            and all(isinstance(p, int) and p >= 1 for p in poses)
            and all(isinstance(p, int) and p >= 1 for _, p in sent["avoided_states"])
            and all(isinstance(x, int) and 0 <= x < _U32 for x in words)
        )
        if not fits:
            for name, p in (("from_pose", start_pose), ("to_pose", task_pose)):
                if p is not None and not (isinstance(p, int) and 1 <= p < _U32):
                    raise Rejected(name, 0, p, f"{name} {p!r}: pose classes are numbered from 1")
        self._precheck(endpoint, sent, fits)

        def fill(mem) -> None:
            if alternatives:
                k = w.WirePosedAlternativesRequest.from_buffer(mem)
                k.alternatives = alternatives
                q = k.query
            else:
                q = w.WirePosedPlanRequest.from_buffer(mem)
            q.object, q.from_, q.to, q.horizon = sent["object"], sent["from"], sent["to"], horizon or 0
            q.from_pose, q.to_pose = start_pose or 0, task_pose or 0
            q.policy = 1 if policy == "demonstrated" else 0
            q.excluded_count, q.avoided_count = len(sent["excluded"]), len(sent["avoided"])
            q.avoided_state_count = len(sent["avoided_states"])
            for i, (a, b) in enumerate(sent["excluded"]):
                q.excluded[i][0], q.excluded[i][1] = a, b
            for i, g in enumerate(sent["avoided"]):
                q.avoided[i] = g
            for i, (g, p) in enumerate(sent["avoided_states"]):
                q.avoided_states[i][0], q.avoided_states[i][1] = g, p

        head, found = self._call(endpoint, fill, v.posed_alternatives if alternatives else v.posed_plan)
        self._check(head, endpoint, sent)
        names = POSE_CLASSES.get(slug, ())
        for plan in found if alternatives else [found]:
            if len(names) == plan.pose_classes:
                plan.pose_names = list(names)
        return Answer(found, head[1])

    def _class_slug(self, obj: int) -> str:
        """The slug of object `obj`'s class ("" outside the daemon's objects)."""
        names = self._names()
        if not 0 <= obj < len(names.object_class):
            return ""
        return names.classes[names.object_class[obj]]

    def _object_name(self, obj: int) -> str:
        """The name of object `obj` ("" outside the daemon's objects)."""
        names = self._names().object_names
        return names[obj] if 0 <= obj < len(names) else ""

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
        if not isinstance(candidates, (list, tuple)):
            candidates = list(candidates)
        obj, task_id = self.object(object), self.grasp(task)
        n = len(candidates)
        if n > r.MAX_CANDIDATES or not (0 <= obj < _U32 and 0 <= task_id < _U32):
            self._rank_slowly(obj, task_id, method, parameter, candidates)  # raises the refusal

        def fill(mem) -> None:
            v.RANK_REQUEST.pack_into(mem, v.RANK_REQUEST_AT, obj, task_id, code, n, parameter)
            # The common case, (grasp id, quality, id) tuples, packed as given: struct
            # refuses what does not fit the wire, and the slow path says why.
            pack, at = v.CANDIDATE.pack_into, v.CANDIDATES_AT
            for c in candidates:
                if type(c) is not tuple or len(c) != 3 or type(c[0]) is not int:
                    raise _NotPlain
                grasp, quality, ident = c
                none_q, none_id = quality is None, ident is None
                pack(mem, at, grasp, not none_q, 0.0 if none_q else quality, 0 if none_id else ident, not none_id)
                at += _CANDIDATE_SIZE

        try:
            head, found = self._call("rank", fill, v.ranked)
        except (_NotPlain, struct.error, TypeError):
            head, found = self._rank_slowly(obj, task_id, method, parameter, candidates)
        if head[2] != r.OK:
            self._check(head, "rank", self._rank_sent(obj, task_id, method, parameter, candidates))
        if len(found) != n:
            raise InhandError("malformed response from the daemon: another number of ranked candidates than sent")
        return Answer(found, head[1])

    def _rank_sent(self, obj: int, task: int, method: str, parameter: float, candidates: Sequence) -> dict:
        """What a ranking sends, each candidate as (grasp id, quality, id), checked."""
        entries = []
        for i, c in enumerate(candidates):
            grasp, quality, ident = self._candidate(i, c)
            if ident is not None:
                try:
                    ident = operator.index(ident)  # ints, and numpy's
                except TypeError:
                    pass
                if type(ident) is not int or not 0 <= ident < _U64:
                    raise Rejected(
                        "candidate.has_id", i, ident, f"candidate {i}: id {ident!r} is not an integer in 0..2^64"
                    )
            entries.append((grasp, None if quality is None else float(quality), ident))
        return {"object": obj, "task": task, "method": method, "parameter": parameter, "candidates": entries}

    def _rank_slowly(self, obj: int, task: int, method: str, parameter: float, candidates: Sequence) -> tuple:
        """A ranking whose candidates are not all plain tuples, or that the wire cannot
        carry: each candidate converted and checked, then sent."""
        sent = self._rank_sent(obj, task, method, parameter, candidates)
        entries = sent["candidates"]
        fits = len(entries) <= r.MAX_CANDIDATES and all(0 <= x < _U32 for x in (obj, task, *(e[0] for e in entries)))
        self._precheck("rank", sent, fits)
        code = METHODS[method][0]

        def fill(mem) -> None:
            v.RANK_REQUEST.pack_into(mem, v.RANK_REQUEST_AT, obj, task, code, len(entries), parameter)
            for k, (grasp, quality, ident) in enumerate(entries):
                v.CANDIDATE.pack_into(
                    mem, v.CANDIDATES_AT + k * _CANDIDATE_SIZE, grasp, quality is not None,
                    0.0 if quality is None else quality, 0 if ident is None else ident, ident is not None,
                )

        return self._call("rank", fill, v.ranked)

    def _candidate(self, i: int, c: object) -> tuple:
        """A candidate as (grasp id, quality, id), from any of the forms `rank` takes."""
        if isinstance(c, (int, str)):
            return self.grasp(c), None, None
        if isinstance(c, tuple):
            if not 1 <= len(c) <= 3:
                raise TypeError(f"candidate {i}: give (grasp, quality, id), not {c!r}")
            grasp, quality, ident = (tuple(c) + (None, None))[:3]
            return self.grasp(grasp), quality, ident
        return self.grasp(c.grasp), getattr(c, "quality", None), getattr(c, "id", None)

    def demonstrate(self, object: ObjectLike, sequence: Sequence[GraspLike]) -> int:
        """Reports the grasps a person went through (the last is the task grasp);
        returns the first generation that includes it. A busy learner is retried until
        the timeout, as the Rust client does."""
        grasps = [self.grasp(g) for g in sequence]
        sent = {"object": self.object(object), "grasps": grasps}
        fits = len(grasps) <= r.MAX_PLAN_GRASPS and all(0 <= x < _U32 for x in [sent["object"], *grasps])
        self._precheck("demonstration", sent, fits)

        def fill(mem) -> None:
            q = w.WireDemonstrationRequest.from_buffer(mem)
            q.object, q.grasp_count = sent["object"], len(grasps)
            for i, g in enumerate(grasps):
                q.grasps[i] = g

        return self._event("demonstration", fill, sent)

    def classify(self, diameter_mm: float, length_mm: float) -> Classification:
        """The object class of a cylinder (Table 4.4's naive Bayes): the most probable
        class and the posterior of every class."""
        sent = {"diameter": float(diameter_mm), "length": float(length_mm)}

        def fill(mem) -> None:
            q = w.WireClassifyRequest.from_buffer(mem)
            q.diameter_mm, q.length_mm = sent["diameter"], sent["length"]

        head, answer = self._call("classify", fill)
        self._check(head, "classify", sent)
        return Classification(
            answer.class_, self.first_object(answer.class_), list(answer.posterior[: answer.class_count])
        )

    def classify_cloud(self, points: object) -> CloudFit:
        """The cylinder fit and object class of a segmented point cloud (mm): an (n, 3)
        numpy array (any float dtype), a float32 buffer of that shape, or a sequence of
        (x, y, z); at most 65,536 points (more are refused, never truncated). The
        points are copied into the shared-memory request in one move and fitted by the
        daemon's worker thread. Raises `Rejected` naming a point that is not finite by
        its index, in the Rust client's words."""
        buffer, count = cloud.cloud_buffer(points)
        if count > cloud.MAX_CLOUD_POINTS:
            raise Rejected("point_count", 0, count, cloud.too_many(count))

        def fill(mem) -> None:
            q = w.WireClassifyCloudRequest.from_buffer(mem)
            q.point_count = count
            # One memcpy from the caller's buffer into shared memory.
            memoryview(q.points).cast("B")[: len(buffer)] = buffer

        head, a = self._call("classify-cloud", fill)
        _, _, status, bad_field, bad_index = head
        if status in (r.INVALID_FIELD, r.CAPACITY_EXCEEDED):
            rejection = (status, bad_field, bad_index)
            name = r.FIELD_NAMES[bad_field] if 0 <= bad_field < len(r.FIELD_NAMES) else str(bad_field)
            raise Rejected(name, bad_index, count, cloud.sentence(buffer, count, rejection))
        self._check(head, "classify-cloud", {})
        methods = {1: "cylinder", 2: "approximation"}
        if a.method not in methods or not 0 < a.class_count <= len(a.posterior):
            raise InhandError("malformed response from the daemon: a cloud answer outside the contract")
        return CloudFit(
            methods[a.method], a.diameter_mm, a.length_mm, tuple(a.axis), tuple(a.centre_mm), a.rms_mm,
            a.inlier_fraction, a.arc_degrees,
            Classification(a.class_, self.first_object(a.class_), list(a.posterior[: a.class_count])),
        )

    def report(
        self,
        object: ObjectLike,
        start: GraspLike,
        end: GraspLike,
        success: bool,
        actions: Optional[Sequence[str]] = None,
        start_pose: int | None = None,
        end_pose: int | None = None,
    ) -> int:
        """Reports an executed transition from `start` towards `end`; returns the first
        generation that includes it. `actions` names the action sequence the executor
        ran (one the daemon's hand offers for the transition, e.g. `["synergy-gait"]`);
        without it the trial counts for the sequence the plan named. A busy learner is
        retried until the timeout, as the Rust client does.

        `start_pose` and `end_pose` (numbered from 1, as `plan_posed` takes them) name
        the pose classes before and after: with `start == end` the trial is an in-hand
        rotation, and the daemon learns its success for that object, grasp and pair of
        poses; a grasp change keeps its pose class (`end_pose` defaults to `start_pose`).

        >>> client.report("pen", 14, 14, False, start_pose=3, end_pose=1)   # doctest: +SKIP
        """
        obj, from_id, to_id = self.object(object), self.grasp(start), self.grasp(end)
        if start_pose is not None or end_pose is not None:
            slug = self._class_slug(obj)
            start_pose = None if start_pose is None else pose_number(slug, start_pose, "start_pose")
            end_pose = None if end_pose is None else pose_number(slug, end_pose, "end_pose")
        if (start_pose is None) != (end_pose is None) and from_id != to_id:
            # A grasp change keeps its pose class.
            start_pose = end_pose = start_pose if end_pose is None else end_pose
        if (start_pose is None) != (end_pose is None):
            raise ValueError(
                "start_pose and end_pose: a rotation names both pose classes (numbered from 1, or by name)"
            )
        sent = {"object": obj, "from": from_id, "to": to_id, "success": success}
        if start_pose is not None:
            sent["from_pose"], sent["to_pose"] = start_pose, end_pose
        codes = action_codes(actions) if actions is not None else bytes(MAX_SEQUENCE_ACTIONS)
        fits = all(0 <= sent[k] < _U32 for k in ("object", "from", "to"))
        fits = fits and all(sent.get(k, 1) >= 1 for k in ("from_pose", "to_pose"))
        self._precheck("outcome", sent, fits)

        def fill(mem) -> None:
            q = w.WireOutcomeRequest.from_buffer(mem)
            q.object, q.from_, q.to, q.success = sent["object"], sent["from"], sent["to"], 1 if success else 0
            for k, c in enumerate(codes):
                q.actions[k] = c
            # A number past the wire's word goes as its largest, which no object has: the
            # daemon refuses it in the core's words, as the Rust client's does.
            q.from_pose, q.to_pose = (min(sent.get(k, 0), 0xFFFF) for k in ("from_pose", "to_pose"))

        return self._event("outcome", fill, sent)

    def report_batch(self, first: int, outcomes: Sequence[tuple]) -> int:
        """Reports up to 64 outcomes `(object, start, end, success)` in one request,
        numbered `first`, `first + 1`, ... (`P/outcome-stream`), and waits until all
        are logged and folded; returns the last one's number. All are taken or, if one
        is bad, none (`Rejected` names it). `outcome_stream` keeps several batches in
        flight instead of waiting for each."""
        if not 1 <= len(outcomes) <= 64:
            raise ValueError(f"a batch carries 1 to 64 outcomes, not {len(outcomes)}")
        stream = self.outcome_stream(batch=len(outcomes), window=1)
        stream._next = first
        for o in outcomes:
            stream.send(*o)
        return stream.flush()

    def outcome_stream(self, batch: int = 64, window: int = 4) -> "OutcomeStream":
        """A stream of outcomes numbered from 1 (`inhand.stream.OutcomeStream`):
        `send` (waits for room in the window), `try_send` (raises `WindowFull`),
        `flush` and `acked_through`, as the Rust client's."""
        from .stream import OutcomeStream

        return OutcomeStream(self, batch, window)

    def _event(self, endpoint: str, fill, sent: dict) -> int:
        """Sends an event, retrying while the learner is busy, until the timeout."""
        deadline = time.monotonic() + self.timeout
        while True:
            head, _ = self._call(endpoint, fill)
            if head[2] != r.BUSY_RETRY or time.monotonic() > deadline:
                self._check(head, endpoint, sent)
                return head[1]
            self.busy_retries += 1
            time.sleep(0.001)

    def stats(self) -> Stats:
        """The daemon's generation, uptime, counters."""
        head, answer = self._call("stats", _nothing)
        self._check(head, "stats", {})
        return Stats(
            generation=head[1],
            pid=answer.pid,
            uptime_s=answer.uptime_ns / 1e9,
            events_folded=answer.events_folded,
            last_sequence=answer.last_sequence,
            queue_depth=answer.queue_depth,
            object_count=answer.object_count,
            horizon=answer.horizon,
            serving_mode=answer.serving_mode,
            requests={
                w.KINDS.get(k, f"kind-{k}"): sum(answer.requests[k])
                for k in range(min(answer.kind_count, w.MAX_KINDS))
            },
            hot_path_allocations=answer.hot_path_allocations,
        )
