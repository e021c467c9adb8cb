"""Plans without a round trip: a view of the daemon's policy tables in shared memory
(`P/policies`, PROTOCOL.md "Policy tables"), the Python twin of the Rust client's
`Policies`.

The view holds one sample, the tables of one generation, and reads it in place
through `memoryview`s of the shared memory (no copy; `numpy.frombuffer` over
`Tables.values` and the others gives arrays without one either). The daemon never
writes a sample it has sent, so what the view reads cannot change under it.
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass

import iceoryx2 as iox

from . import _wire as w
from ._views import Malformed, action_names
from ._refusals import GRASP_ID_MAX as MAX_GRASPS
from ._refusals import MAX_HORIZON
from .errors import InhandError, Unavailable
from .results import Answer, Plan

#: The contract's limit on a sample's object classes (`schemas/src/codes.rs`); the
#: grasp and horizon limits are the refusals' own.
MAX_OBJECTS = 32
#: Samples a subscriber may hold at once: the one it reads and the newer one.
BORROWED = 2


@dataclass(frozen=True, slots=True)
class Layout:
    """Where the arrays of a sample are, in words, checked against its header."""

    grasps: int
    objects: int
    horizon: int

    @property
    def values_at(self) -> int:
        return self.objects * self.grasps * self.grasps

    @property
    def cells(self) -> int:
        return self.objects * self.grasps * (self.horizon + 1) * self.grasps

    @property
    def next_at(self) -> int:
        return self.values_at + self.cells

    @property
    def actions_at(self) -> int:
        return self.next_at + (self.cells + 3) // 4

    @property
    def transitions(self) -> int:
        return self.objects * self.grasps * self.grasps

    @property
    def words(self) -> int:
        return self.actions_at + (self.transitions + 1) // 2

    @classmethod
    def of(cls, header: w.WirePoliciesHeader, length: int) -> "Layout":
        """The layout `header` describes for a slice of `length` words, or
        `InhandError` saying what does not fit (the Rust view's words)."""
        if header.version != w.SCHEMA_VERSION:
            raise InhandError("malformed response from the daemon: policy tables of another schema version")
        fits = (
            1 <= header.grasps <= MAX_GRASPS
            and 1 <= header.objects <= MAX_OBJECTS
            and 1 <= header.horizon <= MAX_HORIZON
        )
        if not fits:
            raise InhandError("malformed response from the daemon: policy tables larger than the contract allows")
        layout = cls(header.grasps, header.objects, header.horizon)
        expected = (layout.words, 0, layout.values_at, layout.next_at, layout.actions_at, layout.words)
        given = (header.words, header.probabilities_at, header.values_at, header.next_at, header.actions_at, length)
        if expected != given:
            raise InhandError("malformed response from the daemon: policy tables whose sizes do not match their header")
        return layout


class Tables:
    """One sample's tables, read in place. It keeps the sample it reads: hold at most
    one besides the view's (a subscriber may borrow two samples at once).

    `probabilities[(object * n + from) * n + to]`, `values` and `next` at
    `((object * n + task) * (horizon + 1) + steps) * n + state` (0-based grasps;
    `next` holds grasp ids 1..n, 0 for none), and each transition's named action
    codes at `actions[4 * ((object * n + from) * n + to)]`, 4 bytes, as PROTOCOL.md
    lays them out.
    """

    __slots__ = ("_sample", "header", "layout", "probabilities", "values", "next", "actions", "generation")

    def __init__(self, sample, header: w.WirePoliciesHeader, layout: Layout, words: memoryview) -> None:
        self._sample = sample
        self.header = header
        self.layout = layout
        # Read-only: the subscriber's mapping is, and a write would fault.
        raw = words.cast("B").toreadonly()
        self.probabilities = raw[: layout.values_at * 8].cast("d")
        self.values = raw[layout.values_at * 8 : layout.next_at * 8].cast("d")
        self.next = raw[layout.next_at * 8 : layout.actions_at * 8].cast("H")[: layout.cells]
        self.actions = raw[layout.actions_at * 8 : layout.actions_at * 8 + 4 * layout.transitions]
        self.generation = header.generation

    def release(self) -> None:
        """Lets the sample go (the views become unusable)."""
        for view in (self.actions, self.next, self.values, self.probabilities):
            view.release()
        self._sample = None

    def plan(self, obj: int, start: int, task: int) -> Plan:
        """The plan service's answer from grasp id `start` to `task` for class `obj`
        (ids already checked against the catalog): the walk of PROTOCOL.md."""
        n, h = self.layout.grasps, self.layout.horizon
        s, t = start - 1, task - 1
        base = (obj * n + t) * (h + 1) * n
        values, nxt, probabilities = self.values, self.next, self.probabilities
        value = values[base + h * n + s]
        if not 0.0 <= value <= 1.0:
            raise InhandError("malformed response from the daemon: policy value outside [0, 1]")
        if value <= 0.0:
            return Plan([], 0.0, [])
        grasps, steps, actions, probability = [start], [], [], 1.0
        k = h
        while s != t and k > 0:
            g = nxt[base + k * n + s]
            if g == 0:
                return Plan([], 0.0, [])
            if g > n:
                raise InhandError("malformed response from the daemon: policy table names a grasp outside the taxonomy")
            p = probabilities[(obj * n + s) * n + g - 1]
            if not 0.0 <= p <= 1.0:
                raise InhandError("malformed response from the daemon: step probability outside [0, 1]")
            steps.append(p)
            at = 4 * ((obj * n + s) * n + g - 1)
            try:
                actions.append(action_names(bytes(self.actions[at : at + 4])))
            except Malformed as e:
                raise InhandError(f"malformed response from the daemon: {e}") from None
            probability *= p
            grasps.append(g)
            s = g - 1
            k -= 1
        if s != t:
            return Plan([], 0.0, [])
        return Plan(grasps, probability, steps, actions)

    def value(self, obj: int, start: int, task: int) -> float:
        """V*: the best success probability of reaching `task` from `start` within the
        horizon (the relevance the rank service ranks by)."""
        n, h = self.layout.grasps, self.layout.horizon
        return self.values[((obj * n + task - 1) * (h + 1) + h) * n + start - 1]


class Policies:
    """A view of the policy tables of the daemon `client` talks to; made by
    `Client.policies()`.

    `plan(object, start, task)` takes the newest published tables (`refresh`) and walks
    them in place: the daemon's plan service's answer for the same generation (no
    exclusions, avoided grasps or alternatives, at the daemon's horizon, following the
    model), without a request. Names resolve through the client; everything the tables
    do not answer goes to the client's calls.
    """

    def __init__(self, client, timeout: float = 2.0) -> None:
        self._client = client
        self.prefix = client.prefix
        try:
            service = (
                client._node.service_builder(iox.ServiceName.new(f"{self.prefix}/policies"))
                .publish_subscribe(iox.Slice[ctypes.c_uint64])
                .user_header(w.WirePoliciesHeader)
                .history_size(1)
                .subscriber_max_buffer_size(1)
                .subscriber_max_borrowed_samples(BORROWED)
                .enable_safe_overflow(True)
                .open()
            )
            self._subscriber = service.subscriber_builder().buffer_size(1).create()
        except Exception as e:  # iceoryx2 raises its own error types
            raise Unavailable(
                self.prefix,
                f"no policy tables ({e or type(e).__name__}): the daemon publishes them unless "
                "started with serving.policy_tables = false",
            ) from None
        self._tables: Tables | None = None
        deadline = time.monotonic() + timeout
        # The daemon hands a new subscriber the current tables within a few ms.
        while not self.refresh():
            if time.monotonic() > deadline:
                raise Unavailable(self.prefix, f"no policy tables arrived within {timeout} s")
            time.sleep(0.0002)

    def refresh(self) -> bool:
        """Takes the newest published tables, if newer than the held ones; returns
        whether it did. A sample whose header or size is wrong raises `InhandError` and
        the held one is kept."""
        taken = False
        while True:
            try:
                sample = self._subscriber.receive()
            except Exception as e:
                raise InhandError(f"receiving the policy tables failed: {e}") from None
            if sample is None:
                return taken
            header = w.WirePoliciesHeader.from_address(sample.user_header_ptr)
            # The element count from the sample's own header: the binding's
            # `payload().len()` counts bytes for slices of wider elements (0.10).
            length = sample.header.number_of_elements
            layout = Layout.of(header, length)
            words = memoryview((ctypes.c_uint64 * length).from_address(sample.payload_ptr))
            old, self._tables = self._tables, Tables(sample, header, layout, words)
            if old is not None:
                old.release()
            taken = True

    def tables(self) -> Tables:
        """The held tables."""
        assert self._tables is not None
        return self._tables

    @property
    def generation(self) -> int:
        """The generation of the held tables."""
        return self.tables().generation

    def plan(self, object, start, task) -> Answer:
        """The daemon's plan from `start` to `task` for `object` (names or ids, as
        `Client.plan` takes them), read from the newest tables. Ids outside the
        catalog raise `Rejected` with the plan service's sentence."""
        self.refresh()
        return self.plan_held(object, start, task)

    def plan_held(self, object, start, task) -> Answer:
        """`plan` on the held tables, without looking for newer ones."""
        client = self._client
        sent = {
            "object": client.object(object),
            "from": client.grasp(start),
            "to": client.grasp(task),
            "excluded": [],
            "avoided": [],
            "horizon": None,
            "alternatives": 0,
            "policy": "model",
        }
        tables = self.tables()
        layout = tables.layout
        ok = (
            type(sent["object"]) is int
            and type(sent["from"]) is int
            and type(sent["to"]) is int
            and 0 <= sent["object"] < layout.objects
            and 1 <= sent["from"] <= layout.grasps
            and 1 <= sent["to"] <= layout.grasps
        )
        if not ok:
            client._precheck("plan", sent, False)
        return Answer(tables.plan(sent["object"], sent["from"], sent["to"]), tables.generation)

    def close(self) -> None:
        """Lets the held sample and the subscriber go."""
        if self._tables is not None:
            self._tables.release()
            self._tables = None
        self._subscriber = None
