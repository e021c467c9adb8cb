"""Model updates against a real daemon: every folded report is announced once, with
the objects it changed, and the newest announcement is the last report's generation
and the stats service's count."""

import time

import inhand


def collect(updates, events, timeout=10.0):
    seen = []
    deadline = time.monotonic() + timeout
    while sum(u.events for u in seen) < events and time.monotonic() < deadline:
        update = updates.next(0.5)
        if update is not None:
            seen.append(update)
    return seen


def test_reports_are_announced_with_the_objects_they_changed(daemon):
    client = inhand.Client(daemon.prefix)
    updates = client.subscribe_updates()
    assert updates.try_next() is None, "nothing was announced before any report"
    generation = 0
    for obj, start, task, success in [("pen", 8, 6, False), ("pen", 6, 22, True), ("can", 9, 8, True)]:
        generation = client.report(obj, start, task, success)
    seen = collect(updates, 3)
    assert sum(u.events for u in seen) == 3, seen
    # A trial moves its object and, through the class pool, its class-mates.
    changed = {c for u in seen for c in u.changed}
    assert changed == {"pen", "spoon", "test tube", "can", "bottle", "spray"}, seen
    assert all(u.generation > u.previous_generation for u in seen)
    newest = seen[-1]
    assert newest.generation == generation
    stats = client.stats()
    assert newest.events_folded == stats.events_folded == 3
    # A new subscriber gets the latest announcement first.
    late = client.subscribe_updates().next(2.0)
    assert late == newest


def test_a_prefix_without_a_daemon_is_unavailable():
    import pytest

    with pytest.raises(inhand.Unavailable):
        inhand.Client("inhand-test-no-daemon-here", timeout=0.2).subscribe_updates()
