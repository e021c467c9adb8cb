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
# The shipped objects by id: each class's first object, then the others.
OBJECTS = [
    "key", "mug handle", "pen", "ladle", "mug body", "phone", "orange", "book", "bottle",
    "spoon", "test tube", "marker", "screwdriver", "hammer", "remote control", "rubik's cube",
    "sponge", "can", "spray",
]


def offline_plan(obj: int, start: int, task: int) -> dict:
    out = subprocess.run(
        [str(binary("inhand")), "--offline", "--json", "plan", "--object", OBJECTS[obj], "--from", str(start), "--to", str(task)],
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
    queries = [(rng.randrange(19), rng.randint(1, 33), rng.randint(1, 33)) for _ in range(300)]
    lines = "".join(json.dumps({"object": OBJECTS[o], "from": a, "to": b}) + "\n" for o, a, b in queries)
    batch = subprocess.run(
        [str(binary("inhand")), "--offline", "--json", "plan", "--batch"], input=lines, capture_output=True, text=True, check=True
    )
    for (obj, start, task), line in zip(queries, batch.stdout.splitlines(), strict=True):
        expected = json.loads(line)
        got = client.plan(OBJECTS[obj], start, task).value
        assert got == client.plan(obj, start, task).value, "by name and by index alike"
        assert got.grasps == expected["sequence"], (obj, start, task)
        assert got.probability == expected["probability"], (obj, start, task)


def test_the_model_is_the_daemons_and_learns(daemon):
    client = inhand.Client(daemon.prefix)
    before = client.model().value
    assert before.objects[:3] == ["key", "mug handle", "pen"] and len(before.grasps) == 33
    assert len(before.objects) == 19 and before.objects[10] == "test tube"
    assert before.classes[before.object_class[10]] == "pen" and before.pool_strength == 10.0
    can = before.objects.index("can")
    client.report("can", 9, 8, True)
    after = client.model().value
    assert after.generation > before.generation
    assert after.attempts[can][8][7] == before.attempts[can][8][7] + 1
    assert after.successes[can][8][7] == before.successes[can][8][7] + 1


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


def offline_rank(obj: int, task: int, candidates, method: str) -> dict:
    args = [str(binary("inhand")), "--offline", "--json", "rank", "--object", OBJECTS[obj], "--task", str(task), "--method", method]
    for grasp, quality in candidates:
        args += ["--candidate", f"{grasp}:{quality}"]
    return json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)


def test_rankings_equal_the_offline_planners(daemon):
    client = inhand.Client(daemon.prefix)
    rng = random.Random(11)
    for k in range(30):
        obj, task = rng.randrange(19), rng.randint(1, 33)
        method = list(inhand.METHODS)[k % 3]
        candidates = [(rng.randint(1, 33), round(rng.random(), 3)) for _ in range(rng.randint(1, 16))]
        expected = offline_rank(obj, task, candidates, method)["ranked"]
        got = client.rank(OBJECTS[obj], task, candidates, method=method).value
        assert [(r.grasp, r.quality, r.plan.grasps, r.selected) for r in got] == [
            (e["grasp"], e["quality"], e["sequence"], e["selected"]) for e in expected
        ], (obj, task, candidates, method)
        assert [r.relevance for r in got] == [e["relevance"] for e in expected]
        assert [r.score for r in got] == [e["score"] for e in expected]
        # (grasp id, quality, id) tuples take the fast path and must agree.
        plain = client.rank(obj, task, [(g, q, i) for i, (g, q) in enumerate(candidates)], method=method).value
        assert [(r.grasp, r.quality, r.plan, r.relevance, r.score) for r in plain] == [
            (r.grasp, r.quality, r.plan, r.relevance, r.score) for r in got
        ]
        assert [candidates[r.id] for r in plain] == [(r.grasp, r.quality) for r in plain]


def test_candidates_as_objects_keep_their_ids(daemon):
    class Candidate:
        def __init__(self, grasp, quality, id):
            self.grasp, self.quality, self.id = grasp, quality, id

    client = inhand.Client(daemon.prefix)
    ranked = client.rank("can", 8, [Candidate(9, 0.7, 100), Candidate(6, 0.9, 101), (1, 0.95, 102)]).value
    assert [r.id for r in ranked] == [101, 100, 102]
    assert [r.grasp for r in ranked] == [6, 9, 1]


def test_demonstrations_are_counted_and_bad_ones_name_the_grasp(daemon):
    client = inhand.Client(daemon.prefix)
    assert client.demonstrate("pen", [8, 6, 22, 5, 15]) > 1
    with pytest.raises(inhand.Rejected) as refused:
        client.demonstrate("can", [9, 30, 8])
    assert (refused.value.field, refused.value.index, refused.value.value) == ("grasps", 1, 30)


@pytest.mark.parametrize("wait", ["spin", "event", "auto"])
def test_every_wait_mode_answers(daemon, wait):
    client = inhand.Client(daemon.prefix, wait=wait)
    for _ in range(50):
        assert client.plan("test tube", 8, 15).value.grasps == [8, 6, 22, 2, 15]
    assert client.report("can", 9, 8, True) > 1
