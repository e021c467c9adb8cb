"""A learner whose queue holds one event, under four reporting processes: events are
answered busy, the package sends them again, and every one is folded exactly once."""

from __future__ import annotations

import multiprocessing

import inhand

PROCESSES, EVENTS = 4, 40


def reporter(prefix: str, worker: int, out) -> None:
    try:
        client = inhand.Client(prefix, timeout=20.0)
        generations = []
        for k in range(EVENTS):
            # 9 -> 8 and 8 -> 9: grasps the bottle can be held in, interleaved per worker.
            start, end = (9, 8) if (k + worker) % 2 else (8, 9)
            generations.append(client.report("bottle", start, end, k % 3 != 0))
        out.put((worker, client.busy_retries, generations))
    except Exception as e:  # reported to the test, which fails with it
        out.put((worker, None, repr(e)))


def test_busy_answers_are_retried_and_nothing_is_lost_or_doubled(start_daemon):
    d = start_daemon("[learner]\nqueue_capacity = 1\nmax_batch = 1\n[storage]\ndurability = \"fsync\"\n")
    context = multiprocessing.get_context("spawn")
    out = context.Queue()
    workers = [context.Process(target=reporter, args=(d.prefix, w, out)) for w in range(PROCESSES)]
    for p in workers:
        p.start()
    results = [out.get(timeout=120) for _ in workers]
    failed = [r for r in results if r[1] is None]
    assert not failed, failed
    for p in workers:
        p.join(timeout=30)
        assert p.exitcode == 0
    retries = sum(r[1] for r in results)
    assert retries > 0, "a queue of one under four reporters should fill"
    for _, _, generations in results:
        assert generations == sorted(generations), "each acknowledgement is at or after the one before"
    client = inhand.Client(d.prefix)
    assert client.stats().events_folded == PROCESSES * EVENTS
    model = client.model().value
    bottle = model.objects.index("bottle")
    assert model.attempts[bottle][8][7] + model.attempts[bottle][7][8] == PROCESSES * EVENTS
