# An executed transition, for the planner's learner (topic `outcomes`).
string object                  # an object's name, e.g. "bottle" or "can"
uint8 start                    # grasp before the attempt, 1-33
uint8 end                      # grasp aimed at, 1-33
bool success                   # end was reached
string[] actions               # the action sequence run (empty: the one the plan named)
string start_pose              # pose class before (e.g. "along+"); "" = not named
string end_pose                # pose class after; start == end with two poses is an in-hand rotation
