"""The Python client against real daemons: answers equal the offline planner's, names
resolve against the daemon's catalog, events are counted, bad input is refused with
the field, and an absent daemon says how to start one."""

import json
import random
import subprocess

import pytest

import inhand
from conftest import binary


#: The shipped classes in index order (`inhand objects`).
CLASSES = ["key", "mug-handle", "pen", "ladle", "mug-body", "phone", "orange", "book", "bottle"]


def offline_plan(obj: int, start: int, task: int) -> dict:
    out = subprocess.run(
        [str(binary("inhand")), "--offline", "--json", "plan", "--object", CLASSES[obj], "--from", str(start), "--to", str(task)],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)


def test_the_pipette_case_and_names(daemon):
    client = inhand.Client(daemon.prefix)
    answer = client.plan("test tube", "prismatic-2-finger", "fixed-hook")
    assert answer.value.grasps == [8, 6, 22, 2, 15]
    assert abs(answer.value.probability - 0.4096) < 1e-9
    assert answer.generation == 1
    assert client.plan((63.0, 120.0), 9, 8).value.reachable


def test_plans_equal_the_offline_planners(daemon):
    client = inhand.Client(daemon.prefix)
    rng = random.Random(7)
    for _ in range(60):
        obj, start, task = rng.randrange(9), rng.randint(1, 33), rng.randint(1, 33)
        expected = offline_plan(obj, start, task)
        got = client.plan(CLASSES[obj], start, task).value
        assert got == client.plan(obj, start, task).value, "by name and by index alike"
        assert got.grasps == expected["sequence"], (obj, start, task)
        assert got.probability == expected["probability"], (obj, start, task)


def test_reports_are_counted_and_generations_grow(daemon):
    client = inhand.Client(daemon.prefix)
    first = client.report("can", 9, 8, True)
    second = client.report("can", 9, 8, False)
    assert second > first > 1
    assert client.stats().events_folded == 2


def test_bad_input_is_rejected_with_the_field(daemon):
    client = inhand.Client(daemon.prefix)
    with pytest.raises(inhand.Rejected) as refused:
        client.report("can", 9, 30, True)  # the can's class cannot be held in grasp 30
    assert refused.value.field == "to" and refused.value.value == 30
    with pytest.raises(inhand.Rejected) as refused:
        client.plan("can", 9, 8, avoid=[8])
    assert refused.value.field == "avoided" and refused.value.index == 0
    with pytest.raises(inhand.Rejected):
        client.plan("anvil", 9, 8)


def test_an_absent_daemon_says_how_to_start_one():
    with pytest.raises(inhand.Unavailable) as absent:
        inhand.Client("inhand-pytest-nobody")
    assert "inhandd --service-prefix inhand-pytest-nobody" in str(absent.value)


def test_the_client_reconnects_after_a_restart(daemon):
    client = inhand.Client(daemon.prefix)
    assert client.plan("can", 9, 8).value.reachable
    daemon.stop()
    with pytest.raises(inhand.Unavailable):
        client.plan("can", 9, 8)
    daemon.start()
    assert client.plan("can", 9, 8).value.reachable
