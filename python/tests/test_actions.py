"""Action sequences from Python: plans name each step's actions as the Rust client
reads them, a report may say which sequence ran, and one the daemon's hand does not
offer, or an unknown action, is refused."""

from __future__ import annotations

import pytest

import inhand


def test_plans_name_each_steps_actions(daemon):
    client = inhand.Client(daemon.prefix)
    plan = client.plan("test tube", "prismatic-2-finger", "fixed-hook").value
    assert plan.grasps == [8, 6, 22, 2, 15]
    assert plan.actions == [["synergy-gait"], ["finger-gait-thumb"], ["open-close"], ["finger-gait-thumb"]]


def test_a_report_of_the_sequence_run_teaches_it(daemon):
    client = inhand.Client(daemon.prefix)
    fingers = ["finger-gait-ring", "finger-gait-little"]
    # The synergy gait the plan names keeps failing; finger by finger works.
    for _ in range(12):
        client.report("pen", 8, 6, False)
    for _ in range(16):
        client.report("pen", 8, 6, True, actions=fingers)
    plan = client.plan("pen", 8, 6).value
    assert plan.grasps == [8, 6]
    assert plan.actions == [fingers]
    assert plan.probability == pytest.approx((10 * 0.2 + 16) / (10 + 16), abs=1e-12)
    with pytest.raises(inhand.Rejected) as refused:
        client.report("pen", 8, 6, True, actions=["rotate-z"])
    assert refused.value.field == "actions"
    with pytest.raises(ValueError, match="unknown action 'juggle'"):
        client.report("pen", 8, 6, True, actions=["juggle"])
