"""What can go wrong, as exceptions that say what to do."""

from __future__ import annotations

#: Field codes of the wire contract (`schemas/src/codes.rs`, `mod field`), by name.
FIELD_NAMES = {
    0: "none", 1: "version", 2: "object", 3: "from", 4: "to", 5: "horizon", 6: "alternatives",
    7: "excluded_count", 8: "excluded", 9: "avoided_count", 10: "avoided", 11: "method",
    12: "parameter", 13: "candidate_count", 14: "candidate_grasp", 15: "candidate_quality",
    16: "candidate_id", 17: "diameter", 18: "length", 19: "success", 20: "reserved",
    21: "policy", 22: "grasp_count", 23: "grasps",
}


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
    """The daemon refused the request: the field at fault, the value sent, the reason."""

    def __init__(self, field: str, index: int, value: object, reason: str) -> None:
        self.field = field
        self.index = index
        self.value = value
        self.reason = reason
        super().__init__(reason)
