"""Posed plans from Python: the daemon's answer is the one `inhand --offline` prints
for the same request (states, probabilities, actions), poses numbered from 1; a pose
the object does not have, or an avoided task state, is refused in the Rust client's
words."""

from __future__ import annotations

import json
import subprocess

import pytest

import inhand

from conftest import binary


def offline(*args: str) -> dict:
    out = subprocess.run(
        [str(binary("inhand")), "--offline", "--json", "plan", *args], capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def label(doc: dict, state: tuple[int, int]) -> str:
    grasp, pose = state
    return f"{grasp}@{doc['poses'][pose - 1]}"


@pytest.mark.parametrize(
    "args, call",
    [
        (["--object", "pen", "--from", "14@along+", "--to", "15@across-"], dict(start_pose=3, task_pose=2)),
        # The class's default pose for the start, any pose for the task.
        (["--object", "pen", "--from", "8@along+", "--to", "15"], {}),
        (["--object", "phone", "--from", "8@normal+.along+", "--to", "14"], {}),
        (
            ["--object", "pen", "--from", "8@across+", "--to", "15@along+", "--exclude", "6-22", "--avoid", "5"],
            dict(start_pose=1, task_pose=3, exclude=[(6, 22)], avoid=[5]),
        ),
    ],
)
def test_a_posed_plan_is_the_offline_one(daemon, args, call):
    client = inhand.Client(daemon.prefix)
    grasps = [a for a in args[3::2]][:2]
    start, task = (int(g.split("@")[0]) for g in grasps)
    plan = client.plan_posed(args[1], start, task, **call).value
    doc = offline(*args)
    assert isinstance(plan, inhand.PosedPlan)
    assert plan.pose_classes == len(doc["poses"])
    assert [label(doc, s) for s in plan.states] == doc["sequence"]
    assert plan.step_probabilities == [s["p"] for s in doc["steps"]]
    assert plan.actions == [s["actions"] for s in doc["steps"]]
    assert plan.probability == doc["probability"]
    assert label(doc, (start, plan.start_pose)) == doc["from"]


@pytest.mark.parametrize(
    "args, call",
    [
        (["--object", "pen", "--from", "14@along+", "--to", "14@across+"], dict(start_pose=3, task_pose=1)),
        (["--object", "phone", "--from", "8@normal-.along+", "--to", "14"], dict(start_pose="normal-.along+")),
        (
            ["--object", "pen", "--from", "8@across+", "--to", "15@along+", "--exclude", "6-22", "--avoid", "5"],
            dict(start_pose=1, task_pose=3, exclude=[(6, 22)], avoid=[5]),
        ),
    ],
)
def test_posed_alternatives_are_the_offline_ones(daemon, args, call):
    client = inhand.Client(daemon.prefix)
    grasps = [a for a in args[3::2]][:2]
    start, task = (int(g.split("@")[0]) for g in grasps)
    plans = client.plan_posed(args[1], start, task, alternatives=16, **call).value
    doc = offline(*args, "--alternatives", "16")
    assert [p.labels for p in plans] == [a["sequence"] for a in doc["alternatives"]]
    assert [p.probability for p in plans] == [a["probability"] for a in doc["alternatives"]]
    assert plans[0].labels == doc["sequence"]
    assert all(len(p.actions) == len(p.states) - 1 for p in plans)
    assert 1 < len(plans) <= 16
    best = client.plan_posed(args[1], start, task, **call).value
    assert plans[0] == best


def test_posed_alternatives_are_refused_in_the_rust_words(daemon):
    client = inhand.Client(daemon.prefix)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, alternatives=17)
    assert refused.value.field == "alternatives"
    assert "17 alternatives asked; between 1 and 16 allowed" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, start_pose=7, alternatives=3)
    assert refused.value.field == "from_pose"
    assert "from pose 7 is not one of this object's pose classes" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, policy="demonstrated", alternatives=3)
    assert refused.value.field == "alternatives"
    assert "use policy=\"model\"" in str(refused.value)


def test_bad_poses_are_refused_in_the_rust_words(daemon):
    client = inhand.Client(daemon.prefix)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, start_pose=7)
    assert refused.value.field == "from_pose"
    assert "from pose 7 is not one of this object's pose classes" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, task_pose=1, avoid_states=[(6, 3), (15, 1)])
    assert refused.value.field == "avoided_states"
    assert refused.value.index == 1
    assert "avoided state 15@1 is the task state: a plan cannot avoid the state it must reach" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, horizon=32)
    assert "horizon 32 is outside 1..=32" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan_posed("pen", 8, 15, start_pose=0)
    assert refused.value.field == "from_pose"
    # Avoiding a state on the way is a replan around it.
    plan = client.plan_posed("pen", 14, 15, start_pose=3, task_pose=1).value
    around = client.plan_posed("pen", 14, 15, start_pose=3, task_pose=1, avoid_states=[plan.states[1]]).value
    assert around.reachable and plan.states[1] not in around.states


def test_a_reported_rotation_teaches_the_daemon_and_bad_ones_are_refused_in_the_rust_words(daemon):
    client = inhand.Client(daemon.prefix)
    # Pen poses: 1 across+, 2 across-, 3 along+; within one transition the plan is the
    # tripod's quarter turn itself (rotate-y, simple: 0.8).
    def turn() -> float:
        return client.plan_posed("pen", 14, 14, start_pose=3, task_pose=1, horizon=1).value.probability

    assert turn() == 0.8
    generations = [client.report("pen", 14, 14, False, start_pose=3, end_pose=1) for _ in range(4)]
    assert generations == sorted(generations) and len(set(generations)) == 4
    weight = 10.0  # DEFAULT_PRIOR_WEIGHT, eq. 4.19
    assert turn() == pytest.approx(weight * 0.8 / (weight + 4), abs=1e-12)
    # A grasp change naming its pose counts for the grasp transition.
    client.report("pen", 8, 6, True, start_pose=3)
    cases = [
        (dict(start_pose=3, end_pose=3), (14, 14), "to_pose", "from and to are both 14@3: a trial changes the grasp or the pose class"),
        (dict(start_pose=3, end_pose=9), (14, 14), "to_pose", "to pose 9 is not one of this object's pose classes"),
        (dict(start_pose=0, end_pose=1), (14, 14), "from_pose", "from pose 0 is not one of this object's pose classes"),
        (dict(start_pose=3, end_pose=1), (8, 6), "to_pose", "from 8@3 to 6@1 changes both the grasp and the pose class"),
    ]
    for poses, (start, end), field, words in cases:
        with pytest.raises(inhand.Rejected) as refused:
            client.report("pen", start, end, True, **poses)
        assert refused.value.field == field, poses
        assert words in str(refused.value), str(refused.value)
    with pytest.raises(ValueError, match="a rotation names both pose classes"):
        client.report("pen", 14, 14, True, start_pose=3)


def test_pose_classes_by_name_and_plans_labelled_as_the_command_line_prints_them(daemon):
    client = inhand.Client(daemon.prefix)
    doc = offline("--object", "pen", "--from", "14@along+", "--to", "15@across-")
    plan = client.plan_posed("pen", 14, 15, start_pose="along+", task_pose="across-").value
    assert plan.pose_names == doc["poses"] == list(inhand.POSE_CLASSES["pen"])
    assert plan.labels == doc["sequence"]
    # Names and numbers are the same request; a name the class lacks says which it has.
    by_number = client.plan_posed("pen", 14, 15, start_pose=3, task_pose=2).value
    assert by_number.states == plan.states
    with pytest.raises(ValueError, match=r"'sideways' is not one of the pen's pose classes \(across\+, across-"):
        client.plan_posed("pen", 14, 15, start_pose="sideways")
    phone = client.plan_posed("phone", 8, 14, start_pose="normal+.along+").value
    assert phone.labels[0] == "8@normal+.along+"
    assert client.plan_posed("orange", 9, 8).value.pose_names == ["any"]
    # A report by name is a report by number.
    client.report("pen", 14, 14, False, start_pose="along+", end_pose="across+")
    assert client.plan_posed("pen", 14, 14, start_pose=3, task_pose=1, horizon=1).value.probability < 0.8


def test_the_demonstrated_walk_over_poses_follows_demonstrations_as_the_offline_cli_does(daemon):
    client = inhand.Client(daemon.prefix)
    for _ in range(6):
        client.demonstrate("pen", [8, 6, 22, 5, 15])
    walk = client.plan_posed("pen", 8, 15, start_pose="along+", policy="demonstrated").value
    assert walk.labels == ["8@along+", "6@along+", "22@along+", "5@along+", "15@along+"]
    model = client.plan_posed("pen", 8, 15, start_pose="along+").value
    assert model.labels != walk.labels
    with pytest.raises(inhand.Rejected, match="policy 'greedy' is not model or demonstrated"):
        client.plan_posed("pen", 8, 15, policy="greedy")
