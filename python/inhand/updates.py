"""The model changing, as it happens: a subscriber of the daemon's `P/model-updates`
(PROTOCOL.md "Model updates"), the Python twin of the Rust client's `ModelUpdates`.

Each announcement is a `ModelUpdate`: the new generation, the one announced before
it, the objects whose probabilities changed in between (their names), the events
folded and the model fingerprint.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import iceoryx2 as iox

from . import _wire as w
from .errors import InhandError, Unavailable

#: The contract's limit on object classes (`schemas/src/codes.rs`).
MAX_OBJECTS = 32
#: Samples a subscriber keeps before the oldest is overwritten (the daemon's setting).
BUFFER = 16


@dataclass(frozen=True, slots=True)
class ModelUpdate:
    """One announcement: `generation` covers every generation after
    `previous_generation`; `changed` are the objects (names) whose probabilities they
    changed: the objects tried and their class-mates, who pool with them."""

    generation: int
    previous_generation: int
    changed: tuple[str, ...]
    events: int
    events_folded: int
    imports: int
    model_fingerprint: int
    published_unix_ns: int


def _checked(update: w.WireModelUpdate, slug) -> ModelUpdate:
    """The announcement, or `InhandError` in the Rust client's words."""
    bad = None
    if update.version != w.SCHEMA_VERSION:
        bad = "a model update of another schema version"
    elif not 1 <= update.objects <= MAX_OBJECTS:
        bad = "a model update's object count is outside 1-32"
    elif update.changed >> update.objects:
        bad = "a model update names an object past the catalog"
    elif update.generation <= update.previous_generation:
        bad = "a model update's generation does not grow"
    if bad is not None:
        raise InhandError(f"malformed response from the daemon: {bad}")
    return ModelUpdate(
        generation=update.generation,
        previous_generation=update.previous_generation,
        changed=tuple(slug(i) for i in range(update.objects) if update.changed >> i & 1),
        events=update.events,
        events_folded=update.events_folded,
        imports=update.imports,
        model_fingerprint=update.model_fingerprint,
        published_unix_ns=update.published_unix_ns,
    )


class ModelUpdates:
    """A subscription (`Client.subscribe_updates()`); the latest announcement made
    before it (if any) comes first."""

    def __init__(self, client) -> None:
        self._client = client
        self.prefix = client.prefix
        try:
            service = (
                client._node.service_builder(iox.ServiceName.new(f"{self.prefix}/model-updates"))
                .publish_subscribe(w.WireModelUpdate)
                .history_size(1)
                .subscriber_max_buffer_size(BUFFER)
                .enable_safe_overflow(True)
                .open()
            )
            self._subscriber = service.subscriber_builder().create()
        except Exception as e:  # iceoryx2 raises its own error types
            raise Unavailable(self.prefix, f"no model updates service ({e or type(e).__name__})") from None

    def try_next(self) -> ModelUpdate | None:
        """The next announcement if one is waiting, else None."""
        try:
            sample = self._subscriber.receive()
        except Exception as e:
            raise InhandError(f"receiving a model update failed: {e}") from None
        if sample is None:
            return None
        update = w.WireModelUpdate.from_address(sample.payload_ptr)
        try:
            return _checked(update, self._client._object_name)
        finally:
            del sample

    def next(self, timeout: float) -> ModelUpdate | None:
        """The next announcement, waiting at most `timeout` seconds (None: none came);
        looked for every 10 ms, a watcher's pace."""
        deadline = time.monotonic() + timeout
        while True:
            update = self.try_next()
            if update is not None:
                return update
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            time.sleep(min(left, 0.01))
