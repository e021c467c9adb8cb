"""Times plan round trips through the bridge's ROS 2 service, as a ROS 2 client over
rmw_zenoh sends them (the zenoh-ros2 row of `inhand bench`). Prints the latency of
each timed call in ns, as a JSON list.

    python3 ros2_bench.py ENDPOINT WARMUP ITERATIONS

ENDPOINT is the bridge's Zenoh listen endpoint (tcp/127.0.0.1:PORT); the service is
/inhand/plan_grasp_sequence on domain 0. The queries are the Rust bench's mix.
"""

import json
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "python" / "tests"))
sys.path.insert(0, str(HERE))

import zenoh  # noqa: E402
from client_bench import mix  # noqa: E402
from rmw_zenoh import PlanResponse, attachment, inhand_types, key, plan_request  # noqa: E402

#: The shipped classes in index order (`inhand objects`).
CLASSES = ["key", "mug-handle", "pen", "ladle", "mug-body", "phone", "orange", "book", "bottle"]


def main() -> None:
    endpoint, warmup, iterations = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)
    k = key(0, "/inhand/plan_grasp_sequence", "inhand_msgs/srv/PlanGraspSequence", inhand_types())
    querier = session.declare_querier(k, timeout=5.0)
    queries = [plan_request(CLASSES[o], str(a), str(b)).serialize() for o, a, b in mix(256)]
    gid = os.urandom(16)

    def call(i: int) -> None:
        replies = [r.ok for r in querier.get(payload=queries[i % 256], attachment=attachment(i + 1, gid)) if r.ok]
        if not replies:
            raise SystemExit(f"no reply on {k}")
        PlanResponse.deserialize(replies[0].payload.to_bytes())

    deadline = time.monotonic() + 20
    while True:  # until the bridge's service is reachable
        try:
            call(0)
            break
        except SystemExit:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    for i in range(warmup):
        call(i)
    samples = [0] * iterations
    for i in range(iterations):
        t = time.perf_counter_ns()
        call(i)
        samples[i] = time.perf_counter_ns() - t
    session.close()
    json.dump(samples, sys.stdout)


if __name__ == "__main__":
    main()
