"""Outcome streams against a real daemon: acknowledged through the last outcome and
folded once, a bad outcome refusing its whole batch with the Rust client's sentence,
and a full window said, never dropped."""

from __future__ import annotations

import pytest

import inhand


def test_a_stream_is_acknowledged_through_its_last_outcome(daemon):
    client = inhand.Client(daemon.prefix)
    stream = client.outcome_stream(batch=32, window=4)
    for k in range(1000):
        assert stream.send("pen", 8, 6, k % 3 != 0) == k + 1
    assert stream.flush() == 1000
    assert stream.unacknowledged == 0
    stats = client.stats()
    assert stats.last_sequence == 1000
    assert stats.requests["outcome-stream"] == 1000 // 32 + 1
    assert stats.hot_path_allocations == 0


def test_a_bad_outcome_refuses_its_batch_naming_it(daemon):
    client = inhand.Client(daemon.prefix)
    stream = client.outcome_stream(batch=10, window=1)
    for _ in range(10):
        stream.send("pen", 8, 6, True)
    stream.flush()
    with pytest.raises(inhand.Rejected) as refused:
        for k in range(10):
            # The pen (object 2) cannot be held in grasp 1.
            stream.send("pen", 33, 1, True) if k == 3 else stream.send("pen", 8, 6, True)
        stream.flush()
    text = str(refused.value)
    assert "outcome 14 of the stream was refused: to grasp 1 is not a grasp object 2 can be held in" in text, text
    assert "nothing of its batch (11 to 20) was taken" in text, text
    assert client.stats().last_sequence == 10
    # One batch in one request, waited for: the same rule.
    assert client.report_batch(21, [("pen", 8, 6, True)] * 5) == 25
    assert client.stats().last_sequence == 15


def test_a_full_window_is_said_and_bad_options_refused(daemon):
    client = inhand.Client(daemon.prefix)
    with pytest.raises(ValueError, match="batch = 65 is outside 1..=64"):
        client.outcome_stream(batch=65)
    stream = client.outcome_stream(batch=1, window=1)
    sent, full = 0, None
    for _ in range(10_000):
        try:
            stream.try_send("pen", 8, 6, True)
            sent += 1
        except inhand.WindowFull as e:
            full = e
            break
    assert full is not None and "window is full" in str(full)
    assert stream.flush() == sent
