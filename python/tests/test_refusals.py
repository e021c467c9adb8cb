"""Refusals in the Rust client's words: every case of `schemas/refusals.json` (written
by `schemas/tests/refusal_sentences.rs` from the Rust types) is rebuilt offline by the
package, then sent to a real daemon, which must refuse it with that rejection and the
package with that sentence."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import inhand
from inhand import _refusals as r

REFUSALS = json.loads((Path(__file__).resolve().parents[2] / "schemas" / "refusals.json").read_text())
SHIPPED = (33, 19)  # the catalog a daemon on its defaults serves: (grasps, objects)
CONTRACT = "the daemon refused the request"


def as_sent(endpoint: str, sent: dict) -> dict:
    """A case's request as the package records what it sent."""
    out = dict(sent)
    if endpoint == "plan":
        out["excluded"] = [tuple(p) for p in sent["excluded"]]
        out["horizon"] = sent["horizon"] or None
    if endpoint == "rank":
        out["parameter"] = float(sent["parameter"])
        out["candidates"] = [(g, None if q is None else float(q), i) for g, q, i in sent["candidates"]]
    if endpoint == "classify":
        out = {k: float(v) for k, v in sent.items()}
    return out


def test_the_code_tables_and_limits_are_the_rust_ones():
    assert list(r.STATUS_NAMES) == REFUSALS["status_names"]
    assert list(r.FIELD_NAMES) == REFUSALS["field_names"]
    limits = REFUSALS["limits"]
    assert (r.GRASP_ID_MAX, r.MAX_HORIZON, r.MAX_ALTERNATIVES, r.MAX_EXCLUDED, r.MAX_AVOIDED) == (
        limits["grasp_id_max"], limits["max_horizon"], limits["max_alternatives"], limits["max_excluded"], limits["max_avoided"],
    )
    assert (r.MAX_CANDIDATES, r.MAX_PLAN_GRASPS) == (limits["max_candidates"], limits["max_plan_grasps"])
    assert list(inhand.ACTION_NAMES) == REFUSALS["action_names"]
    assert {k: list(v) for k, v in inhand.POSE_CLASSES.items()} == REFUSALS["pose_classes"]


@pytest.mark.parametrize("case", REFUSALS["cases"], ids=lambda c: f"{c['endpoint']}: {c['sentence'][:60]}")
def test_each_sentence_is_rebuilt_offline(case):
    rejection = (case["rejection"]["status"], case["rejection"]["field"], case["rejection"]["index"])
    sent = as_sent(case["endpoint"], case["sent"])
    assert r.sentence(case["endpoint"], sent, rejection, SHIPPED) == case["sentence"]
    fault = r._fault(case["endpoint"], sent, SHIPPED)
    if fault is not None and not case["sentence"].startswith(CONTRACT):
        assert fault == (rejection, case["sentence"]), "the core's first fault is the one the daemon names"


def test_floats_print_as_rust_prints_them():
    for x, text in [(1.0, "1"), (-0.0, "-0"), (0.1, "0.1"), (1e20, "100000000000000000000"), (-1e-7, "-0.0000001"),
                    (10000.5, "10000.5"), (float("nan"), "NaN"), (float("inf"), "inf"), (2.5e-320, "0." + "0" * 319 + "25")]:
        assert r.rust_float(x) == text


def send(client: inhand.Client, endpoint: str, sent: dict) -> None:
    s = as_sent(endpoint, sent)
    if endpoint == "plan":
        client.plan(s["object"], s["from"], s["to"], exclude=s["excluded"], avoid=s["avoided"],
                    alternatives=s["alternatives"], horizon=s["horizon"])
    elif endpoint == "rank":
        client.rank(s["object"], s["task"], s["candidates"], method=s["method"], parameter=s["parameter"])
    elif endpoint == "classify":
        client.classify(s["diameter"], s["length"])
    elif endpoint == "outcome":
        client.report(s["object"], s["from"], s["to"], s["success"],
                      start_pose=s.get("from_pose"), end_pose=s.get("to_pose"))
    elif endpoint == "demonstration":
        client.demonstrate(s["object"], s["grasps"])
    else:
        raise AssertionError(endpoint)


def test_the_daemon_refuses_each_case_and_the_package_says_what_rust_says(daemon):
    client = inhand.Client(daemon.prefix)
    cases = [c for c in REFUSALS["cases"] if not c["sentence"].startswith(CONTRACT)]
    fields = set()
    for case in cases:
        with pytest.raises(inhand.Rejected) as refused:
            send(client, case["endpoint"], case["sent"])
        field, index = case["rejection"]["field"], case["rejection"]["index"]
        assert str(refused.value) == case["sentence"], case
        assert (refused.value.field, refused.value.index) == (r.FIELD_NAMES[field], index), case
        fields.add(refused.value.field)
    # Every field a client can get wrong is among them.
    assert fields >= {
        "object", "to", "horizon", "alternatives", "excluded_count", "excluded", "avoided_count", "avoided",
        "parameter", "candidate_count", "candidate.quality", "diameter_mm", "length_mm", "from", "grasp_count", "grasps",
    }
    assert client.stats().events_folded == 0, "nothing refused was folded"


def test_the_value_sent_is_named(daemon):
    client = inhand.Client(daemon.prefix)
    with pytest.raises(inhand.Rejected) as refused:
        client.plan("pen", 8, 15, exclude=[(6, 22), (4, 4)])
    assert (refused.value.field, refused.value.index, refused.value.value) == ("excluded", 1, (4, 4))
    with pytest.raises(inhand.Rejected) as refused:
        client.rank("pen", 15, [(8, 0.5), (3, 7.5, 11)])
    assert (refused.value.field, refused.value.index, refused.value.value) == ("candidate.quality", 1, 7.5)
    with pytest.raises(inhand.Rejected) as refused:
        client.classify(63.0, float("nan"))
    assert refused.value.field == "length_mm" and str(refused.value) == "length NaN mm is not a finite length in (0, 10000] mm"


def test_values_the_wire_cannot_carry_are_refused_before_sending(daemon):
    client = inhand.Client(daemon.prefix)
    cases = [
        (lambda: client.plan("pen", 8, 2**40), "to", "to grasp 1099511627776 is not in the taxonomy"),
        (lambda: client.plan("pen", -1, 15), "from", "from grasp -1 is not in the taxonomy"),
        (lambda: client.plan(-3, 8, 15), "object", "object -3 is not a known object"),
        (lambda: client.plan("pen", 8, 15, horizon=0), "horizon", "horizon 0 is outside 1..=32"),
        (lambda: client.plan("pen", 8, 15, alternatives=-2), "alternatives", "-2 alternatives asked; between 1 and 16 allowed"),
        (lambda: client.demonstrate("pen", [8, 40, 15]), "grasps", "grasp 40, number 2 of the sequence, is not in the taxonomy"),
        (lambda: client.report("pen", 8, 2**33, True), "to", "to grasp 8589934592 is not in the taxonomy"),
        (lambda: client.rank("pen", 15, [(8, 0.5, -1)]), "candidate.has_id", "candidate 0: id -1 is not an integer in 0..2^64"),
    ]
    for call, field, sentence in cases:
        with pytest.raises(inhand.Rejected) as refused:
            call()
        assert (refused.value.field, str(refused.value)) == (field, sentence)
    with pytest.raises(TypeError):
        client.plan("pen", 8.0, 15)
    assert client.stats().events_folded == 0


@pytest.mark.parametrize("entry", REFUSALS["names"], ids=lambda e: f"{e['kind']} {e['text']!r}")
def test_names_resolve_as_the_rust_catalog_resolves_them(daemon_client, entry):
    resolve = daemon_client.grasp if entry["kind"] == "grasp" else daemon_client.object
    if "id" in entry:
        assert resolve(entry["text"]) == entry["id"]
    else:
        with pytest.raises(inhand.Rejected) as refused:
            resolve(entry["text"])
        assert str(refused.value) == entry["sentence"]
        assert refused.value.field == entry["kind"] and refused.value.value == entry["text"]
