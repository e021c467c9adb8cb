"""The export calls against real daemons: an object's demonstrations, the robots
imported from, another robot's counts merged in (once, however often sent), the fleet
(no bridge: refused with what to start), and every endpoint of the list counted by
kind in `stats()`."""

from __future__ import annotations

import json
import subprocess
import tempfile
from pathlib import Path

import pytest

import inhand
from inhand import _wire as w

from conftest import Daemon, binary

LAYOUT = json.loads((Path(__file__).resolve().parents[2] / "schemas" / "layout.json").read_text())


def test_the_generated_endpoint_table_is_the_lists():
    assert list(w.ENDPOINTS) == [e["service"] for e in LAYOUT["endpoints"]]
    for e in LAYOUT["endpoints"]:
        mine = w.ENDPOINTS[e["service"]]
        assert (mine.request.type_name(), mine.response.type_name()) == (e["request"], e["response"])
        assert (mine.runs, mine.wake, mine.kind) == (e["runs"], e["wake"], e["kind"])
    assert w.KINDS == {k["code"]: k["name"] for k in LAYOUT["kinds"]}


def test_demonstrations_are_counted_per_object_and_refused_for_an_unknown_one(daemon):
    client = inhand.Client(daemon.prefix)
    before = client.demonstrations("pen")
    assert before.transitions == 0
    client.demonstrate("pen", [8, 6, 22, 5, 15])
    after = client.demonstrations("pen")
    assert after.transitions == 4
    # A person in 6 on the way to 15 went to 22.
    assert after.counts[15 - 1][6 - 1][22 - 1] == 1
    assert after.policy_prior_weight == before.policy_prior_weight > 0
    with pytest.raises(inhand.Rejected) as refused:
        client.demonstrations(99)
    assert str(refused.value) == "object 99 is not a known object"


def test_another_robots_counts_are_merged_once_and_listed(daemon):
    with tempfile.TemporaryDirectory() as tmp:
        other = Daemon(Path(tmp))
        try:
            robot = inhand.Client(other.prefix)
            for _ in range(3):
                robot.report("pen", 8, 6, False)
            export = robot.model().value
        finally:
            other.stop()
    assert export.origin != 0 and export.last_sequence == 3
    client = inhand.Client(daemon.prefix)
    assert client.imports() == []
    first = client.import_counts(export)
    assert first.added and first.transitions == 1 and first.imported_last == 3
    again = client.import_counts(export)
    assert not again.added and again.imported_last == 3
    (origin,) = client.imports()
    assert (origin.origin, origin.last, origin.attempts, origin.transitions) == (export.origin, 3, 3, 1)
    model = client.model().value
    pen = model.objects.index("pen")
    assert model.attempts[pen][8 - 1][6 - 1] == 3, "imported trials count"
    assert model.own_attempts[pen][8 - 1][6 - 1] == 0, "they are not this robot's own"
    # Its own counts are refused as an import of itself.
    with pytest.raises(inhand.Rejected) as own:
        client.import_counts(model)
    assert own.value.field == "origin"


def test_the_fleet_without_a_bridge_says_what_to_start(daemon):
    with pytest.raises(inhand.Unavailable) as refused:
        inhand.Client(daemon.prefix).fleet()
    assert "inhand-bridge" in str(refused.value)


def test_stats_count_every_endpoint_the_daemon_serves(daemon):
    client = inhand.Client(daemon.prefix)
    client.plan("pen", 8, 15)
    client.plan_posed("pen", 8, 15, alternatives=2)
    client.classify_cloud(_cylinder())
    client.demonstrations("pen")
    client.model()
    stats = client.stats()
    assert stats.hot_path_allocations == 0
    for kind in ("plan", "posed-alternatives", "classify-cloud", "demonstrations", "model"):
        assert stats.requests[kind] >= 1, (kind, stats.requests)
    assert set(stats.requests) == set(w.KINDS.values())


def _cylinder() -> list[tuple[float, float, float]]:
    """A 20 x 80 mm cylinder's side, as `inhand classify --cloud` reads XYZ."""
    import math

    points = []
    for i in range(60):
        for j in range(40):
            a = 2 * math.pi * i / 60
            points.append((10 * math.cos(a), 10 * math.sin(a), 2.0 * j))
    return points


def test_the_cli_and_the_package_list_the_same_imports(daemon):
    out = subprocess.run(
        [str(binary("inhand")), "--service-prefix", daemon.prefix, "--json", "stats"], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["imports"] == [] == inhand.Client(daemon.prefix).imports()
