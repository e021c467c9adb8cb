"""Times queries from Python through the `inhand` package: `inhand bench`'s shm-python
rows. Prints the latency of each timed call in ns, as a JSON list.

    python3 client_bench.py PREFIX plan|rank16 spin|event|view WARMUP ITERATIONS

`view` plans through the policy-table view (`Client.policies()`): no request.

The queries are the Rust bench's (`benches/src/measure.rs`: the same seeded mix of
object, start and task, the same 16 candidates), so the rows compare with its rows.
"""

from __future__ import annotations

import json
import sys
import time

import inhand

MASK = 2**64 - 1


def mix(n: int) -> list[tuple[int, int, int]]:
    """`measure::mix`: the coke can, the pipette, an unreachable pair, then xorshift64."""
    state = 0x9E3779B97F4A7C15

    def next_() -> int:
        nonlocal state
        state ^= (state << 13) & MASK
        state ^= state >> 7
        state ^= (state << 17) & MASK
        return state

    out = [(8, 9, 8), (2, 8, 15), (2, 1, 15)]
    while len(out) < n:
        out.append((next_() % 9, next_() % 33 + 1, next_() % 33 + 1))
    return out


def candidates(n: int) -> list[tuple[int, float, int]]:
    """`measure::candidates`: every grasp in turn, with qualities and ids."""
    return [((i * 7) % 33 + 1, (i % 10) / 10, i) for i in range(n)]


def main() -> None:
    prefix, query, wait = sys.argv[1], sys.argv[2], sys.argv[3]
    warmup, iterations = int(sys.argv[4]), int(sys.argv[5])
    client = inhand.Client(prefix, timeout=5.0, wait="auto" if wait == "view" else wait)
    queries = mix(256)
    c16 = candidates(16)
    if wait == "view":
        if query != "plan":
            raise SystemExit(f"query '{query}' through the view: only plan")
        view = client.policies()

        def call(i: int) -> None:
            o, a, b = queries[i % 256]
            view.plan(o, a, b)
    elif query == "plan":
        def call(i: int) -> None:
            o, a, b = queries[i % 256]
            client.plan(o, a, b)
    elif query == "rank16":
        def call(i: int) -> None:
            o, _, b = queries[i % 256]
            client.rank(o, b, c16)
    else:
        raise SystemExit(f"query '{query}': plan or rank16")
    for i in range(warmup):
        call(i)
    samples = [0] * iterations
    clock = time.perf_counter_ns
    for i in range(iterations):
        t = clock()
        call(i)
        samples[i] = clock() - t
    json.dump(samples, sys.stdout)


if __name__ == "__main__":
    main()
