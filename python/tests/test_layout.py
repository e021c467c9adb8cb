"""The ctypes structures are laid out as the Rust types are (`schemas/layout.json`,
which a Rust test keeps equal to the types)."""

import ctypes
import json
import keyword
from pathlib import Path

from inhand import _wire

LAYOUT = json.loads((Path(__file__).resolve().parents[2] / "schemas" / "layout.json").read_text())


def test_every_payload_has_the_rust_size_alignment_and_field_offsets():
    assert _wire.SCHEMA_VERSION == LAYOUT["schema_version"]
    names = {t["type_name"] for t in LAYOUT["types"]}
    assert set(_wire.BY_TYPE_NAME) == names
    for t in LAYOUT["types"]:
        cls = _wire.BY_TYPE_NAME[t["type_name"]]
        assert cls.type_name() == t["type_name"]
        assert ctypes.sizeof(cls) == t["size"], t["type_name"]
        assert ctypes.alignment(cls) == t["align"], t["type_name"]
        fields = [f[0] for f in cls._fields_]
        expected = [f["name"] + ("_" if keyword.iskeyword(f["name"]) else "") for f in t["fields"]]
        assert fields == expected, t["type_name"]
        for f, name in zip(t["fields"], expected):
            descriptor = getattr(cls, name)
            assert (descriptor.offset, descriptor.size) == (f["offset"], f["size"]), (t["type_name"], name)


def test_the_user_header_is_16_bytes():
    assert ctypes.sizeof(_wire.U128) == LAYOUT["user_header"]["size"]
    assert _wire.U128.type_name() == LAYOUT["user_header"]["type_name"]


def test_the_struct_views_read_and_write_the_fields_they_name():
    from inhand import _views as v

    assert v.PLAN_SIZE == ctypes.sizeof(_wire.WirePlan)
    assert v.RANKED_SIZE == ctypes.sizeof(_wire.WireRanked)
    assert v.CANDIDATE.size == ctypes.sizeof(_wire.WireCandidate)
    assert v.REQUEST_HEADER.size == ctypes.sizeof(_wire.RequestHeader)
    assert v.RESPONSE_HEADER.size == ctypes.sizeof(_wire.ResponseHeader)

    header = _wire.ResponseHeader(sequence=9, generation=4, status=1, bad_field=5, bad_index=2)
    assert v.RESPONSE_HEADER.unpack(bytes(header)) == (9, 4, 1, 5, 2)

    plan = _wire.WirePlanRequest()
    v.REQUEST_HEADER.pack_into(plan, 0, 1, 0, 77)
    v.PLAN_REQUEST.pack_into(plan, v.PLAN_REQUEST_AT, 2, 8, 15, 6, 3, 1, 2, 1)
    assert (plan.header.version, plan.header.sequence) == (1, 77)
    assert (plan.object, plan.from_, plan.to, plan.horizon, plan.alternatives) == (2, 8, 15, 6, 3)
    assert (plan.excluded_count, plan.avoided_count, plan.policy) == (1, 2, 1)

    rank = _wire.WireRankRequest()
    v.RANK_REQUEST.pack_into(rank, v.RANK_REQUEST_AT, 2, 15, 1, 2, 0.25)
    v.CANDIDATE.pack_into(rank, v.CANDIDATES_AT + v.CANDIDATE.size, 9, 1, 0.5, 2**63 + 5, 1)
    assert (rank.object, rank.task, rank.method, rank.candidate_count, rank.parameter) == (2, 15, 1, 2, 0.25)
    c = rank.candidates[1]
    assert (c.grasp, c.has_quality, c.quality, c.id, c.has_id, c._reserved) == (9, 1, 0.5, 2**63 + 5, 1, 0)

    response = _wire.WireRankResponse()
    response.count = 2
    entry = response.ranked[1]
    entry.candidate.grasp, entry.candidate.has_quality, entry.candidate.quality = 9, 1, 0.5
    entry.candidate.id, entry.candidate.has_id = 12, 1
    entry.request_index, entry.selected, entry.relevance, entry.score = 1, 1, 0.75, 0.625
    entry.plan.probability, entry.plan.grasp_count = 0.375, 3
    entry.plan.grasps[0], entry.plan.grasps[1], entry.plan.grasps[2] = 9, 6, 15
    entry.plan.step_p[0], entry.plan.step_p[1] = 0.5, 0.75
    ranked = v.ranked(response)
    assert len(ranked) == 2
    r = ranked[1]
    assert (r.grasp, r.quality, r.id, r.selected, r.relevance, r.score) == (9, 0.5, 12, True, 0.75, 0.625)
    assert (r.plan.grasps, r.plan.probability, r.plan.step_probabilities) == ([9, 6, 15], 0.375, [0.5, 0.75])
    assert ranked[0].quality is None and ranked[0].id is None and ranked[0].plan.grasps == []

    plans = _wire.WirePlanResponse()
    plans.plan_count = 1
    plans.plans[0].probability, plans.plans[0].grasp_count = 0.5, 2
    plans.plans[0].grasps[0], plans.plans[0].grasps[1] = 8, 3
    plans.plans[0].step_p[0] = 0.5
    (p,) = v.plans(plans)
    assert (p.grasps, p.probability, p.step_probabilities) == ([8, 3], 0.5, [0.5])


def test_a_response_out_of_range_is_malformed_not_a_crash():
    import pytest

    from inhand import _views as v

    plans = _wire.WirePlanResponse()
    plans.plan_count = 17
    with pytest.raises(v.Malformed):
        v.plans(plans)
    plans.plan_count, plans.plans[0].grasp_count = 1, 34
    with pytest.raises(v.Malformed):
        v.plans(plans)
    response = _wire.WireRankResponse()
    response.count = 65
    with pytest.raises(v.Malformed):
        v.ranked(response)


def test_the_ctypes_module_is_what_the_generator_writes_from_layout_json():
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    import wire_gen

    installed = Path(_wire.__file__).read_text()
    assert installed == wire_gen.generate(LAYOUT), "run `python tools/wire_gen.py` after a layout change"
