"""The client's calls that read or merge whole exports, served by the daemon's
maintenance thread (and the fleet by a bridge): the learned model, an object's
demonstrations, the robots imported from, the fleet, and another robot's counts merged
in. A part of `Client`, kept apart so the client's file is its queries and events."""

from __future__ import annotations

import ctypes

from . import _refusals as r
from . import _wire as w
from ._catalog import ObjectLike, _nothing, _text
from .errors import Rejected
from .results import Answer, Demonstrations, FleetPeer, Imported, ImportedOrigin, Model, cube


def _origin(hi: int, lo: int) -> int:
    return (hi << 64) | lo


def _flat(cells) -> list[int]:
    """A model's (objects, grasps, grasps) counts, nested lists or a numpy array, flat."""
    if hasattr(cells, "ravel"):
        return [int(x) for x in cells.ravel().tolist()]
    return [int(x) for plane in cells for row in plane for x in row]


class ExportCalls:
    """Export calls for `Client` (which provides `_call`, `_check` and `object`)."""

    def model(self) -> Answer:
        """The learned transition model ([`Model`]) and its generation: its
        probabilities, every count (this robot's and imported) and this robot's own."""
        head, answer = self._call("model", _nothing)
        self._check(head, "model", {})
        objects, grasps = answer.object_count, answer.grasp_count
        model = Model(
            generation=head[1],
            prior_weight=answer.prior_weight,
            horizon=answer.horizon,
            objects=[_text(answer.object_names[i]) for i in range(objects)],
            grasps=[_text(answer.grasp_slugs[i]) for i in range(grasps)],
            p=cube(answer.p, objects, grasps),
            attempts=cube(answer.attempts, objects, grasps),
            successes=cube(answer.successes, objects, grasps),
            own_attempts=cube(answer.own_attempts, objects, grasps),
            own_successes=cube(answer.own_successes, objects, grasps),
            origin=_origin(answer.origin_hi, answer.origin_lo),
            last_sequence=answer.last_sequence,
            catalog_fingerprint=answer.catalog_fingerprint,
            classes=[_text(answer.class_slugs[i]) for i in range(answer.class_count)],
            object_class=[answer.object_class[i] for i in range(objects)],
            pool_strength=answer.pool_strength,
        )
        return Answer(model, head[1])

    def demonstrations(self, object: ObjectLike) -> Demonstrations:
        """An object's demonstration counts and the weight of the policy they update."""
        obj = self.object(object)
        if not 0 <= obj < 2**32:
            raise Rejected("object", 0, obj, f"object {obj} does not fit the wire's word")

        def fill(mem) -> None:
            w.WireDemonstrationsRequest.from_buffer(mem).object = obj

        head, a = self._call("demonstrations", fill)
        self._check(head, "demonstrations", {"object": obj})
        g = a.grasp_count
        n = g * g * g
        flat = list(a.counts[:n])
        try:
            import numpy  # optional

            counts = numpy.array(flat).reshape(g, g, g)
        except ImportError:
            counts = [[flat[(t * g + s) * g : (t * g + s + 1) * g] for s in range(g)] for t in range(g)]
        return Demonstrations(
            generation=head[1],
            object=a.object,
            transitions=a.transitions,
            policy_prior_weight=a.policy_prior_weight,
            counts=counts,
        )

    def imports(self) -> list[ImportedOrigin]:
        """The robots this model imported counts from."""
        head, a = self._call("imports", _nothing)
        self._check(head, "imports", {})
        return [
            ImportedOrigin(
                origin=_origin(o.origin_hi, o.origin_lo),
                last=o.last,
                attempts=o.attempts,
                transitions=o.transitions,
                imported_unix_ns=o.imported_unix_ns,
            )
            for o in a.origins[: min(a.count, len(a.origins))]
        ]

    def fleet(self) -> list[FleetPeer]:
        """The robots of the fleet, as the `inhand-bridge` beside the daemon sees them
        (`Unavailable` when no bridge runs)."""
        head, a = self._call("fleet", _nothing)
        self._check(head, "fleet", {})
        return [
            FleetPeer(
                origin=_origin(p.origin_hi, p.origin_lo),
                name=_text(p.name),
                published_last=p.published_last,
                seen_unix_ns=p.seen_unix_ns,
                present=p.present == 1,
                own=p.own == 1,
            )
            for p in a.peers[: min(a.count, len(a.peers))]
        ]

    def import_counts(self, export: Model) -> Imported:
        """Merges another robot's own counts (its `model()`) into this daemon's model,
        as a fleet bridge does: logged durably, counted once however often it is sent."""
        attempts, successes = _flat(export.own_attempts), _flat(export.own_successes)
        objects = len(export.objects)

        def fill(mem) -> None:
            q = w.WireImportRequest.from_buffer(mem)
            q.origin_hi, q.origin_lo = export.origin >> 64, export.origin & (2**64 - 1)
            q.first, q.last = 1, export.last_sequence
            q.catalog_fingerprint = export.catalog_fingerprint
            q.object_count, q.grasp_count = objects, len(export.grasps)
            n = min(len(attempts), len(q.attempts))
            (ctypes.c_uint64 * n).from_buffer(q.attempts)[:] = attempts[:n]
            (ctypes.c_uint64 * n).from_buffer(q.successes)[:] = successes[:n]

        head, a = self._call("import", fill)
        if head[2] != r.OK:
            self._check(head, "import", {"origin": export.origin})
        return Imported(
            generation=head[1],
            added=a.added == 1,
            transitions=a.transitions,
            imported_last=a.imported_last,
        )
