# One ranked candidate, best first in RankInitialGrasps' answer.
inhand_msgs/GraspCandidate candidate
bool selected                  # passed the method's threshold
float64 relevance              # success probability of reaching the task from it
float64 score                  # the merged score ranked by
inhand_msgs/GraspSequence plan # the sequence from it to the task
