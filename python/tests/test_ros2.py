"""The bridge's ROS 2 interface, checked by a client written from rmw_zenoh's design
document (ros2/rmw_zenoh `docs/design.md`) and REP 2011, not from the bridge's code:
PyPI's eclipse-zenoh for the network, pycdr2 for CDR, and the RIHS01 type hashes of
`ros/inhand_msgs` computed here from the interface files. Loopback endpoints only,
multicast scouting off.
"""


import json
import os
import socket
import struct
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

zenoh = pytest.importorskip("zenoh", reason="PyPI's eclipse-zenoh (pip install eclipse-zenoh)")
from conftest import Daemon, binary  # noqa: E402
from rmw_zenoh import (  # noqa: E402
    ClassifyRequest, ClassifyResponse, GraspCandidate, ModelUpdate, Outcome, PlanResponse, RankRequest,
    RankResponse, add, attachment, base_types, dds, inhand_types, key, plan_request, rihs01,
)

def test_the_hash_computation_gives_ros_own_hashes():
    # From rmw_zenoh's design document: add_two_ints and chatter.
    types = base_types()
    add(types, "example_interfaces/srv/AddTwoInts", "int64 a\nint64 b\n---\nint64 sum\n")
    add(types, "std_msgs/msg/String", "string data\n")
    assert rihs01("example_interfaces/srv/AddTwoInts", types).endswith(
        "e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a")
    assert rihs01("std_msgs/msg/String", types).endswith(
        "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ros_bridge():
    """A daemon, a bridge beside it serving ROS 2 on domain 0 under /inhand, and a
    Zenoh session of this test connected to it over loopback."""
    with tempfile.TemporaryDirectory() as tmp:
        daemon = Daemon(Path(tmp) / "d")
        port = free_port()
        config = Path(tmp) / "bridge.toml"
        config.write_text(
            f'service_prefix = "{daemon.prefix}"\nrobot = "pytest"\n[zenoh]\n'
            f'listen = ["tcp/127.0.0.1:{port}"]\nmulticast_scouting = false\n'
            '[fleet]\nenabled = false\n[ros]\ndomain_id = 0\nnamespace = "/inhand"\n')
        log = open(Path(tmp) / "bridge.log", "wb")
        bridge = subprocess.Popen([str(binary("inhand-bridge")), "--config", str(config)],
                                  stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"')
        conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
        conf.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
        conf.insert_json5("scouting/multicast/enabled", "false")
        session = None
        try:
            session = zenoh.open(conf)
            yield daemon, session, inhand_types(), bridge
        finally:
            if session is not None:
                session.close()
            bridge.terminate()
            bridge.wait(timeout=20)
            log.close()
            daemon.stop()


def call(session, service: str, type_name: str, types: dict, request, response_type, seq: int = 1):
    gid = os.urandom(16)
    k = key(0, f"/inhand/{service}", type_name, types)
    deadline = time.monotonic() + 20
    while True:  # the bridge's queryable appears once it connected
        replies = list(session.get(k, payload=request.serialize(), attachment=attachment(seq, gid), timeout=5.0))
        answers = [r.ok for r in replies if r.ok is not None]
        if answers or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert answers, f"no reply on {k}"
    reply = answers[0]
    att = reply.attachment.to_bytes()
    assert len(att) == 33 and att[16] == 16, att.hex()
    assert struct.unpack("<q", att[:8])[0] == seq and att[17:] == gid, "the reply carries the request's number and GID"
    return response_type.deserialize(reply.payload.to_bytes())


def offline(*args: str) -> dict:
    out = subprocess.run([str(binary("inhand")), "--offline", "--json", *args], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_plan_rank_and_classify_answer_as_the_offline_planner(ros_bridge):
    daemon, session, types, _ = ros_bridge
    plan_type = "inhand_msgs/srv/PlanGraspSequence"
    got = call(session, "plan_grasp_sequence", plan_type, types, plan_request("test tube", "8", "fixed-hook"), PlanResponse)
    assert got.error == "" and got.generation == 1
    assert list(got.sequences[0].grasps) == [8, 6, 22, 2, 15]
    for obj, start, task in [("bottle", "9", "8"), ("pen", "1", "15"), ("mug-handle", "3", "17"), ("orange", "9", "11")]:
        got = call(session, "plan_grasp_sequence", plan_type, types, plan_request(obj, start, task), PlanResponse)
        expected = offline("plan", "--object", obj, "--from", start, "--to", task)
        assert list(got.sequences[0].grasps) == expected["sequence"], (obj, start, task)
        assert got.sequences[0].probability == expected["probability"]
        assert [list(s.actions) for s in got.sequences[0].step_actions] == [
            step["actions"] for step in expected["steps"]], (obj, start, task)
    # Replanning: an excluded transition and alternatives.
    got = call(session, "plan_grasp_sequence", plan_type, types,
               plan_request("pen", "8", "15", exclude_from=[6], exclude_to=[22], alternatives=3), PlanResponse)
    expected = offline("plan", "--object", "pen", "--from", "8", "--to", "15", "--exclude", "6-22", "--alternatives", "3")
    assert [list(s.grasps) for s in got.sequences] == [a["sequence"] for a in expected["alternatives"]]
    # By dimensions, classified first.
    got = call(session, "plan_grasp_sequence", plan_type, types,
               plan_request("", "9", "8", diameter_mm=63.0, length_mm=120.0), PlanResponse)
    assert got.error == "" and got.sequences[0].grasps
    # Refused: the Rust client's sentence, no sequences.
    got = call(session, "plan_grasp_sequence", plan_type, types, plan_request("pen", "8", "15", avoid=[15]), PlanResponse)
    assert got.sequences == [] and got.error == "avoided grasp 15 is the task grasp: a plan cannot avoid the grasp it must reach"

    candidates = [GraspCandidate(9, True, 0.7, 100), GraspCandidate(6, True, 0.9, 101), GraspCandidate(1, False, 0.0, 102)]
    got = call(session, "rank_initial_grasps", "inhand_msgs/srv/RankInitialGrasps", types,
               RankRequest("can", 0.0, 0.0, "8", candidates, "", -1.0), RankResponse)
    expected = offline("rank", "--object", "can", "--task", "8", "--candidate", "9:0.7", "--candidate", "6:0.9",
                       "--candidate", "1")["ranked"]
    ids = {9: 100, 6: 101, 1: 102}
    assert [(r.candidate.grasp, r.candidate.id, r.selected) for r in got.ranked] == [
        (e["grasp"], ids[e["grasp"]], e["selected"]) for e in expected]
    assert [r.candidate.has_quality for r in got.ranked] == [e["quality"] is not None for e in expected]
    assert [r.relevance for r in got.ranked] == [e["relevance"] for e in expected]
    assert [list(r.plan.grasps) for r in got.ranked] == [e["sequence"] for e in expected]

    got = call(session, "classify_object", "inhand_msgs/srv/ClassifyObject", types, ClassifyRequest(63.0, 120.0), ClassifyResponse)
    expected = offline("classify", "--diameter-mm", "63", "--length-mm", "120")
    assert got.error == "" and got.object_class == expected["class"]
    assert got.object.replace(" ", "-") == expected["class"], "the class's first object"
    assert len(got.classes) == 9 and abs(sum(got.posterior) - 1.0) < 1e-9
    got = call(session, "classify_object", "inhand_msgs/srv/ClassifyObject", types, ClassifyRequest(-1.0, 120.0), ClassifyResponse)
    assert got.error == "diameter -1 mm is not a finite length in (0, 10000] mm"


def test_the_graph_shows_the_node_its_services_and_topics(ros_bridge):
    _, session, types, _ = ros_bridge
    deadline = time.monotonic() + 20
    tokens: list[str] = []
    while time.monotonic() < deadline:
        tokens = [str(r.ok.key_expr) for r in session.liveliness().get("@ros2_lv/0/**", timeout=5.0) if r.ok]
        if len(tokens) >= 6:
            break
        time.sleep(0.1)
    assert any(t.endswith("/NN/%/%inhand/inhand_bridge") for t in tokens), tokens
    for kind, name, type_name in [("SS", "plan_grasp_sequence", "inhand_msgs/srv/PlanGraspSequence"),
                                  ("SS", "rank_initial_grasps", "inhand_msgs/srv/RankInitialGrasps"),
                                  ("SS", "classify_object", "inhand_msgs/srv/ClassifyObject"),
                                  ("MS", "outcomes", "inhand_msgs/msg/Outcome"),
                                  ("MP", "model_updates", "inhand_msgs/msg/ModelUpdate")]:
        tail = f"/{kind}/%/%inhand/inhand_bridge/%inhand%{name}/{dds(type_name)}/{rihs01(type_name, types)}/"
        assert any(tail in t for t in tokens), (tail, tokens)


def test_an_outcome_published_is_learned_and_announced(ros_bridge):
    daemon, session, types, _ = ros_bridge
    updates = session.declare_subscriber(key(0, "/inhand/model_updates", "inhand_msgs/msg/ModelUpdate", types))
    publisher = session.declare_publisher(key(0, "/inhand/outcomes", "inhand_msgs/msg/Outcome", types))
    gid = os.urandom(16)
    deadline = time.monotonic() + 30
    update = None
    n = 0
    while update is None and time.monotonic() < deadline:
        n += 1
        actions = ["finger-gait-middle"] if n % 2 else []
        publisher.put(Outcome("can", 9, 8, True, actions).serialize(), attachment=attachment(n, gid))
        sample = updates.try_recv()
        for _ in range(20):
            if sample is not None:
                break
            time.sleep(0.05)
            sample = updates.try_recv()
        if sample is not None:
            update = ModelUpdate.deserialize(sample.payload.to_bytes())
    assert update is not None, "no model update after publishing outcomes"
    # The bottle and its class-mates, who pool with it.
    assert update.generation > 1 and update.changed_objects == ["bottle", "can", "spray"], update
    assert len(update.model_fingerprint) == 16
    stats = subprocess.run([str(binary("inhand")), "--service-prefix", daemon.prefix, "--json", "stats"],
                           capture_output=True, text=True, check=True)
    assert json.loads(stats.stdout)["events_folded"] >= 1


def test_grasp_at_pose_plans_over_poses_and_a_rotation_outcome_is_learned(ros_bridge):
    daemon, session, types, _ = ros_bridge
    plan_type = "inhand_msgs/srv/PlanGraspSequence"
    got = call(session, "plan_grasp_sequence", plan_type, types, plan_request("pen", "14@along+", "15@across-"),
               PlanResponse)
    expected = offline("plan", "--object", "pen", "--from", "14@along+", "--to", "15@across-")
    assert got.error == "", got.error
    sequence = got.sequences[0]
    assert [f"{g}@{p}" for g, p in zip(sequence.grasps, sequence.poses)] == expected["sequence"]
    assert sequence.probability == expected["probability"]
    assert [list(s.actions) for s in sequence.step_actions] == [s["actions"] for s in expected["steps"]]
    # A plan over grasps alone carries no poses; a pose the object does not have is
    # refused in words; posed alternatives are the offline ones.
    got = call(session, "plan_grasp_sequence", plan_type, types, plan_request("pen", "8", "15"), PlanResponse)
    assert list(got.sequences[0].poses) == []
    got = call(session, "plan_grasp_sequence", plan_type, types, plan_request("pen", "8@sideways", "15"), PlanResponse)
    assert got.sequences == [] and got.error.startswith("start '8@sideways': "), got.error
    got = call(session, "plan_grasp_sequence", plan_type, types,
               plan_request("pen", "8@along+", "15", alternatives=5), PlanResponse)
    expected = offline("plan", "--object", "pen", "--from", "8@along+", "--to", "15", "--alternatives", "5")
    assert got.error == "", got.error
    assert [[f"{g}@{p}" for g, p in zip(s.grasps, s.poses)] for s in got.sequences] == [
        a["sequence"] for a in expected["alternatives"]
    ]
    assert [s.probability for s in got.sequences] == [a["probability"] for a in expected["alternatives"]]
    got = call(session, "plan_grasp_sequence", plan_type, types,
               plan_request("pen", "8@along+", "15", policy="demonstrated"), PlanResponse)
    expected = offline("plan", "--object", "pen", "--from", "8@along+", "--to", "15", "--policy", "demonstrated")
    assert got.error == "" and [f"{g}@{p}" for g, p in zip(got.sequences[0].grasps, got.sequences[0].poses)] == expected["sequence"]

    # Failed quarter turns, published as outcomes with poses: the one-transition plan
    # of that turn loses probability (eq. 4.19).
    turn = plan_request("pen", "14@along+", "14@across+", horizon=1)
    before = call(session, "plan_grasp_sequence", plan_type, types, turn, PlanResponse).sequences[0].probability
    publisher = session.declare_publisher(key(0, "/inhand/outcomes", "inhand_msgs/msg/Outcome", types))
    gid = os.urandom(16)
    deadline = time.monotonic() + 30
    after, n = before, 0
    while after >= before and time.monotonic() < deadline:
        n += 1
        publisher.put(Outcome("pen", 14, 14, False, [], "along+", "across+").serialize(), attachment=attachment(n, gid))
        time.sleep(0.05)
        after = call(session, "plan_grasp_sequence", plan_type, types, turn, PlanResponse, seq=n + 1).sequences[0].probability
    assert before == 0.8 and after < before, (before, after)
