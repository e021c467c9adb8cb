"""Grasp synthesis proposes 50 candidate initial grasps with a quality each; rank them
by how likely they lead to the task grasp.

    python examples/rank_candidates.py [PREFIX]
"""

import random
import sys
from dataclasses import dataclass

import inhand


@dataclass
class Candidate:
    """What a grasp-synthesis step might hand over."""

    grasp: int
    quality: float
    id: int


client = inhand.Client(sys.argv[1] if len(sys.argv) > 1 else "inhand")
rng = random.Random(3)
synthesised = [Candidate(rng.randint(1, 33), round(rng.uniform(0.2, 1.0), 2), k) for k in range(50)]
# The coke can, to be poured (grasp 8); the object given by its dimensions, classified first.
ranking = client.rank((66.0, 122.0), 8, synthesised, method="weighted", parameter=0.3).value
for r in ranking[:5]:
    print(f"candidate {r.id:2}: grasp {r.grasp:2} quality {r.quality:.2f} relevance {r.relevance:.3f} score {r.score:.3f} via {r.plan.grasps}")
