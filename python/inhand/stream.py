"""Outcome streams: outcomes sent as fast as trials happen, many in flight, each
acknowledged by a watermark once the daemon has logged and folded it
(`P/outcome-stream`), as the Rust client's `OutcomeStream`.

>>> stream = client.outcome_stream(batch=64, window=4)       # doctest: +SKIP
>>> for outcome in trials:                                    # doctest: +SKIP
...     stream.send("pen", 8, 6, True)
>>> stream.flush()                                            # doctest: +SKIP
10000
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field as _field
from typing import TYPE_CHECKING

from . import _refusals as r
from . import _wire as w
from .errors import InhandError, Rejected, Timeout, WindowFull

if TYPE_CHECKING:
    from .client import Client

MAX_STREAM_BATCH = 64
"""Most outcomes one stream request carries."""


@dataclass
class _InFlight:
    pending: object
    sequence: int
    first: int
    outcomes: list = _field(default_factory=list)
    sent: float = 0.0


class OutcomeStream:
    """A client's stream of outcomes, numbered from 1 (`Client.outcome_stream`)."""

    def __init__(self, client: "Client", batch: int = MAX_STREAM_BATCH, window: int = 4) -> None:
        if not 1 <= batch <= MAX_STREAM_BATCH:
            raise ValueError(f"stream option batch = {batch} is outside 1..=64")
        if not 1 <= window <= 1024:
            raise ValueError(
                f"stream option window = {window} is outside 1..=1024 "
                "(and at most the daemon's serving.max_active_requests)"
            )
        self._client = client
        self.batch, self.window = batch, window
        self._next = 1
        self._buffer: list[dict] = []
        self._in_flight: deque[_InFlight] = deque()
        self._acked_through = 0
        self._newest = 0  # the highest generation an acknowledgement named

    @property
    def acked_through(self) -> int:
        """The highest stream sequence such that it and every one before it is logged
        and folded (0 before the first acknowledgement)."""
        return self._acked_through

    @property
    def unacknowledged(self) -> int:
        """Outcomes sent or queued and not yet acknowledged."""
        return self._next - 1 - self._acked_through

    def send(self, object, start, end, success: bool) -> int:
        """Queues an outcome and returns its stream sequence; a full batch is sent,
        first waiting (up to the client's timeout) for room in the window."""
        return self._queue(object, start, end, success, wait=True)

    def try_send(self, object, start, end, success: bool) -> int:
        """`send` that never waits: raises `WindowFull` when a full batch finds no room
        (that outcome is not taken)."""
        return self._queue(object, start, end, success, wait=False)

    def flush(self) -> int:
        """Sends what is queued and waits until every outcome sent is acknowledged and
        the generation that includes them serves plans; returns the watermark.

        A stream's acknowledgement means logged and counted: under a backlog the daemon
        publishes the generation it names a little later (`learner.max_unpublished_ms`).
        After `flush`, every plan includes what the stream sent."""
        if self._buffer:
            self._ship(wait=True)
        deadline = time.monotonic() + self._client.timeout
        while self._in_flight:
            if not self._poll_answers():
                self._wait_a_little(deadline)
        while self._client.stats().generation < self._newest:
            self._wait_a_little(deadline)
        return self._acked_through

    def poll(self) -> int:
        """Reads the answers that came, without waiting; returns the watermark."""
        self._poll_answers()
        return self._acked_through

    def _queue(self, object, start, end, success: bool, wait: bool) -> int:
        c = self._client
        sent = {"object": c.object(object), "from": c.grasp(start), "to": c.grasp(end), "success": bool(success)}
        if len(self._buffer) == self.batch:
            self._ship(wait)  # a full batch a try_send left behind
        seq = self._next
        self._buffer.append(sent)
        self._next += 1
        if len(self._buffer) == self.batch:
            try:
                self._ship(wait)
            except WindowFull:
                if wait:
                    raise
        return seq

    def _ship(self, wait: bool) -> None:
        deadline = time.monotonic() + self._client.timeout
        while len(self._in_flight) >= self.window:
            if self._poll_answers():
                continue
            if not wait:
                outcomes = sum(len(b.outcomes) for b in self._in_flight)
                raise WindowFull(
                    f"the stream's window is full: {len(self._in_flight)} batches ({outcomes} outcomes) "
                    "wait for their acknowledgement; call poll() or flush(), or use send(), which waits"
                )
            self._wait_a_little(deadline)
        outcomes, self._buffer = self._buffer, []
        first = self._next - len(outcomes)
        self._in_flight.append(self._send_batch(first, outcomes))

    def _send_batch(self, first: int, outcomes: list) -> _InFlight:
        def fill(mem) -> None:
            q = w.WireOutcomeStreamRequest.from_buffer(mem)
            q.first, q.count = first, len(outcomes)
            for k, o in enumerate(outcomes):
                e = q.outcomes[k]
                e.object, e.from_, e.to, e.success = o["object"], o["from"], o["to"], 1 if o["success"] else 0

        endpoint = "outcome-stream"
        pending, sequence, _ = self._client._send(endpoint, fill)
        return _InFlight(pending, sequence, first, outcomes, time.monotonic())

    def _poll_answers(self) -> bool:
        """Reads every answer that came; True if any did."""
        any_answer = False
        k = 0
        while k < len(self._in_flight):
            b = self._in_flight[k]
            answered = self._client._receive("outcome-stream", b.pending, b.sequence)
            if answered is None:
                if time.monotonic() - b.sent > self._client.timeout:
                    raise Timeout(
                        f"the daemon at prefix '{self._client.prefix}' did not answer within {self._client.timeout} s"
                    )
                k += 1
                continue
            any_answer = True
            del self._in_flight[k]
            head, answer = answered
            last = b.first + len(b.outcomes) - 1
            _, generation, status, bad_field, bad_index = head
            if status == r.OK:
                self._newest = max(self._newest, generation)
                if answer.acked_through != last:
                    raise InhandError("malformed response from the daemon: acked_through is not the batch's last")
                self._acked_through = max(self._acked_through, last)
            elif status == r.BUSY_RETRY:
                # The learner's queue was full: the same batch again, in its place.
                self._in_flight.insert(k, self._send_batch(b.first, b.outcomes))
                k += 1
            elif status in (r.INVALID_FIELD, r.CAPACITY_EXCEEDED) and bad_index < len(b.outcomes):
                sent = b.outcomes[bad_index]
                sentence = r.sentence("outcome", sent, (status, bad_field, 0), self._client._size())
                name = r.FIELD_NAMES[bad_field] if 0 <= bad_field < len(r.FIELD_NAMES) else str(bad_field)
                seq = b.first + bad_index
                raise Rejected(
                    name,
                    bad_index,
                    r.value("outcome", sent, (status, bad_field, 0)),
                    f"outcome {seq} of the stream was refused: {sentence}; "
                    f"nothing of its batch ({b.first} to {last}) was taken",
                )
            elif status == r.STORAGE_FAILED:
                raise InhandError(
                    f"the daemon could not store outcomes {b.first} to {last} of the stream (disk full?); "
                    "they were not taken"
                )
            else:
                self._client._check(head, "outcome-stream", {})
        return any_answer

    def _wait_a_little(self, deadline: float) -> None:
        if time.monotonic() >= deadline:
            raise Timeout(f"the daemon at prefix '{self._client.prefix}' did not answer within {self._client.timeout} s")
        time.sleep(0.00005)


__all__ = ["MAX_STREAM_BATCH", "OutcomeStream"]
