"""The policy-table view against real daemons: plans read in place from the shared
tables equal the plan service's for every query, before and after learning; ids
outside the catalog are refused in the plan service's words; the arrays are the
shared memory itself, read-only; a daemon without tables says so."""

import ctypes
import time

import pytest

import inhand


def all_queries():
    return [(m, a, b) for m in range(19) for a in range(1, 34) for b in range(1, 34)]


def assert_view_matches_service(client, view, generation):
    for m, a, b in all_queries():
        served = client.plan(m, a, b)
        viewed = view.plan(m, a, b)
        assert (served.generation, viewed.generation) == (generation, generation)
        assert viewed.value == served.value, (m, a, b)


def wait_for(view, generation):
    deadline = time.monotonic() + 5
    while view.generation < generation:
        assert time.monotonic() < deadline, f"the view did not reach generation {generation}"
        view.refresh()
        time.sleep(0.001)
    assert view.generation == generation


def test_the_view_plans_what_the_plan_service_answers_before_and_after_learning(daemon):
    client = inhand.Client(daemon.prefix)
    view = client.policies()
    assert view.generation == 1
    assert_view_matches_service(client, view, 1)
    before = view.plan("pen", 8, 6).value
    # Names resolve as the client's do.
    assert view.plan("test tube", "prismatic-2-finger", "fixed-hook").value.grasps == [8, 6, 22, 2, 15]

    generation = 1
    for obj, start, task, success in [("pen", 8, 6, False), ("pen", 6, 22, False), ("can", 9, 8, True)]:
        generation = client.report(obj, start, task, success)
    wait_for(view, generation)
    assert_view_matches_service(client, view, generation)
    # The failure of 8 -> 6 shows in the new tables.
    assert view.plan("pen", 8, 6).value.probability < before.probability
    view.close()


def test_ids_outside_the_catalog_are_refused_in_the_plan_services_words(daemon):
    client = inhand.Client(daemon.prefix)
    view = client.policies()
    for obj, start, task in [(19, 8, 15), (0, 34, 15), (0, 8, 0), (2**40, 8, 15)]:
        with pytest.raises(inhand.Rejected) as served:
            client.plan(obj, start, task)
        with pytest.raises(inhand.Rejected) as viewed:
            view.plan(obj, start, task)
        assert (viewed.value.field, viewed.value.value, str(viewed.value)) == (
            served.value.field,
            served.value.value,
            str(served.value),
        )
    with pytest.raises(inhand.Rejected) as unknown:
        view.plan("pen", "no-such-grasp", 15)
    assert unknown.value.field == "grasp"


def test_the_arrays_are_the_shared_sample_read_only(daemon):
    client = inhand.Client(daemon.prefix)
    view = client.policies()
    tables = view.tables()
    layout = tables.layout
    assert (layout.grasps, layout.objects, layout.horizon) == (33, 19, 9)
    assert tables.header.words == 19 * 15_246 + 1
    assert len(tables.probabilities) == 19 * 33 * 33
    assert len(tables.values) == len(tables.next) == 19 * 33 * 10 * 33
    assert len(tables.actions) == 4 * 19 * 33 * 33 and tables.actions.readonly
    # No copy: every array's memory is the sample's.
    base = tables._sample.payload_ptr
    assert ctypes.addressof(tables.values.obj) == base
    assert tables.values.readonly and tables.next.readonly and tables.probabilities.readonly
    with pytest.raises(TypeError):
        tables.values[0] = 0.5
    # The relevance the rank service ranks by is one lookup.
    ranked = client.rank("pen", 15, [8, 9]).value
    for r in ranked:
        assert tables.value(client.object("pen"), r.grasp, 15) == r.relevance


def test_a_daemon_without_tables_says_so(start_daemon):
    d = start_daemon("[serving]\npolicy_tables = false\n")
    client = inhand.Client(d.prefix)
    with pytest.raises(inhand.Unavailable) as missing:
        client.policies(timeout=0.2)
    assert "serving.policy_tables" in str(missing.value)


def test_the_view_walks_at_the_daemons_horizon(start_daemon):
    # A short horizon, where many plans need every step of it.
    d = start_daemon("[planner]\nhorizon = 3\n")
    client = inhand.Client(d.prefix)
    view = client.policies()
    assert view.tables().layout.horizon == 3
    assert_view_matches_service(client, view, 1)


def test_the_view_follows_the_daemon_through_a_restart(daemon):
    client = inhand.Client(daemon.prefix)
    view = client.policies()
    assert view.generation == 1
    daemon.stop()
    daemon.start()
    generation = client.report("can", 9, 8, False)
    wait_for(view, generation)
    served = client.plan("can", 9, 8).value
    assert served.actions == [["finger-gait-middle"]]
    assert view.plan("can", 9, 8).value == served
