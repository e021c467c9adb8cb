"""`inhand bench` measures this package over shared memory (the shm-python rows) and a
ROS 2 plan call through a bridge (zenoh-ros2) with this interpreter, and prints them in
its table."""

import os
import subprocess
import sys

from conftest import binary


def test_the_quick_bench_has_the_python_rows():
    env = dict(os.environ, INHAND_PYTHON=sys.executable)
    out = subprocess.run(
        [str(binary("inhand")), "bench", "--spawn", "--quick"], capture_output=True, text=True, env=env, timeout=600
    )
    assert out.returncode == 0, out.stderr
    rows = [line.split() for line in out.stdout.splitlines()]
    for query in ("plan", "rank16"):
        for wait in ("spin", "event"):
            row = next((r for r in rows if r[:2] == [query, f"shm-python-{wait}"]), None)
            assert row is not None, f"{query} over shm-python-{wait} missing:\n{out.stdout}"
            n, p50 = int(row[4]), float(row[6])
            assert n >= 1000 and p50 > 0
    view = next((r for r in rows if r[:2] == ["plan", "shm-python-view"]), None)
    assert view is not None and int(view[4]) >= 1000, f"plan over shm-python-view missing:\n{out.stdout}"
    ros2 = next((r for r in rows if r[:2] == ["plan", "zenoh-ros2"]), None)
    assert ros2 is not None and int(ros2[4]) >= 500, f"plan over zenoh-ros2 missing:\n{out.stdout}"
    seed = next(r for r in rows if r[:2] == ["plan", "python-seed"])
    assert float(seed[6]) > 0
