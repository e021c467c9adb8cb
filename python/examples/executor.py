"""An executor that reports what happened after each transition, and a person's
demonstration; each answer names the first model generation that includes it.

    python examples/executor.py [PREFIX]
"""

import random
import sys

import inhand

client = inhand.Client(sys.argv[1] if len(sys.argv) > 1 else "inhand")
rng = random.Random(5)
before = client.stats().generation
for _ in range(20):
    success = rng.random() < 0.7  # what the robot saw
    generation = client.report("can", 9, 8, success)
print(f"20 outcomes reported: generation {before} -> {generation}")
generation = client.demonstrate("pen", [8, 6, 22, 5, 15])
print(f"a demonstration of the pen's regrasp: generation {generation}")
print("events folded:", client.stats().events_folded)
