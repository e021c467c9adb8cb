"""What can go wrong, as exceptions that say what to do."""

from __future__ import annotations


class InhandError(Exception):
    """Any failure of a call to the daemon."""


class Unavailable(InhandError):
    """No daemon serves the prefix (not started, stopped, or restarting)."""

    def __init__(self, prefix: str, detail: str = "") -> None:
        self.prefix = prefix
        why = f" ({detail})" if detail else ""
        super().__init__(
            f"no inhandd is serving prefix '{prefix}'{why}: start one with "
            f"`inhandd --service-prefix {prefix}`"
        )


class Timeout(InhandError):
    """The daemon did not answer within the client's timeout."""


class Busy(InhandError):
    """The daemon's learner stayed busy for the whole timeout; retry later."""


class Rejected(InhandError):
    """A request refused, by the daemon or before sending: `field` is the wire field at
    fault (`"to"`, `"candidate.quality"`, `"grasps"`; `"grasp"` or `"object"` for a
    name that names nothing), `index` its entry in a list field, `value` what was sent
    there, and the message the Rust client's sentence for the same request."""

    def __init__(self, field: str, index: int, value: object, reason: str) -> None:
        self.field = field
        self.index = index
        self.value = value
        self.reason = reason
        super().__init__(reason)


class WindowFull(InhandError):
    """`OutcomeStream.try_send` found every batch of the window waiting for its
    acknowledgement: the outcome was not taken. Call `poll()` or `flush()`, or use
    `send()`, which waits for room."""
