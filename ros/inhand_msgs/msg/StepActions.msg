# The atomic in-hand actions of one plan step, in order (empty: the hand offers no
# sequence for that transition). Names of inhand's action library, e.g. "synergy-gait".
string[] actions
