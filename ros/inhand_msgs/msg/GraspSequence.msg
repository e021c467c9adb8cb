# A grasp sequence from the start grasp to the task grasp (empty: unreachable).
uint8[] grasps                 # Feix taxonomy ids, 1-33, start first
float64 probability            # success probability of the whole sequence
float64[] step_probabilities   # one per transition
StepActions[] step_actions     # one per transition: the actions to execute
string[] poses                 # one per grasp: its pose class (e.g. "along+") when asked with GRASP@POSE; empty for a plan over grasps alone
