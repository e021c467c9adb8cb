"""A control loop that replans on the fly: after an unexpected grasp (the object
slipped into another grasp) and after the low level refused a transition.

    python examples/replan.py [PREFIX]
"""

import sys

import inhand

client = inhand.Client(sys.argv[1] if len(sys.argv) > 1 else "inhand")
tube, task = "test tube", "fixed-hook"
plan = client.plan(tube, "prismatic-2-finger", task).value
print("plan:", " -> ".join(map(str, plan.grasps)), f"p = {plan.probability:.4f}")

# The first transition went wrong: the hand is in grasp 9 instead of 6. Replan from there.
client.report(tube, plan.grasps[0], plan.grasps[1], False)
plan = client.plan(tube, 9, task).value
print("after a slip into 9:", " -> ".join(map(str, plan.grasps)), f"p = {plan.probability:.4f}")

# The low level finds the next transition infeasible: exclude it, ask for two alternatives.
refused = (plan.grasps[0], plan.grasps[1])
alternatives = client.plan(tube, 9, task, exclude=[refused], alternatives=2).value
for k, alternative in enumerate(alternatives, 1):
    print(f"without {refused[0]}-{refused[1]}, #{k}:", " -> ".join(map(str, alternative.grasps)), f"p = {alternative.probability:.4f}")
