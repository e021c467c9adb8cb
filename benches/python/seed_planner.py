#!/usr/bin/env python3
"""The seed's planner in plain Python, as a baseline for `inhand bench`.

The seed thesis ran on a Python stack. This is what a straightforward Python version
of its planner does per query: build the object's transition matrix from the expert
table and the grasp compatibilities, run the finite-horizon backward induction for
the task grasp (horizon 9), and walk the greedy policy from the start grasp.

Usage: seed_planner.py ITERATIONS  -> prints a JSON list of per-plan times in ns.
"""

import json
import pathlib
import sys
import time
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "policies" / "data"
P = {"a": 0.8, "h": 0.2, "N": 0.0}
HORIZON = 9


def load_table():
    n, table = None, {}
    for line in (DATA / "expert_prior.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("grasps"):
            n = int(line.split()[1])
            continue
        row, symbols = line.split("|")
        i = int(row)
        for j, symbol in enumerate(symbols.split(), start=1):
            table[(i, j)] = table[(j, i)] = P[symbol]
    return n, table


def load_objects():
    with open(DATA / "objects.toml", "rb") as f:
        return [set(c["compatible"]) for c in tomllib.load(f)["class"]]


def matrix(n, table, compatible):
    return [[1.0 if i == j else (table.get((i, j), 0.0) if i in compatible and j in compatible else 0.0)
             for j in range(1, n + 1)] for i in range(1, n + 1)]


def plan(p, start, task):
    n = len(p)
    value = [1.0 if s == task else 0.0 for s in range(n)]
    nexts = []
    for _ in range(HORIZON):
        new, choice = value[:], [None] * n
        for s in range(n):
            if s == task:
                continue
            for j in range(n):
                if j != s and p[s][j] > 0.0 and value[j] > 0.0:
                    v = p[s][j] * value[j]
                    if v > new[s]:
                        new[s], choice[s] = v, j
        nexts.append(choice)
        value = new
    if value[start] == 0.0:
        return [], 0.0
    sequence, s, k = [start + 1], start, HORIZON - 1
    while s != task and k >= 0:
        j = next((nexts[level][s] for level in range(k, -1, -1) if nexts[level][s] is not None), None)
        if j is None:
            break
        sequence.append(j + 1)
        s, k = j, k - 1
    return sequence, value[start]


def main():
    iterations = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    n, table = load_table()
    objects = load_objects()
    queries = [(8, 9, 8), (2, 8, 15), (2, 1, 15)] + [((k * 7) % 9, 1 + (k * 5) % 33, 1 + (k * 11) % 33) for k in range(253)]
    samples = []
    for i in range(iterations):
        obj, start, task = queries[i % len(queries)]
        t = time.perf_counter_ns()
        p = matrix(n, table, objects[obj])
        plan(p, start - 1, task - 1)
        samples.append(time.perf_counter_ns() - t)
    print(json.dumps(samples))


if __name__ == "__main__":
    main()
