# A candidate initial grasp from a grasp-synthesis step.
uint8 grasp                    # Feix taxonomy id, 1-33
bool has_quality               # false: no quality metric for this candidate
float64 quality                # in [0, 1] when has_quality
uint64 id                      # the caller's own id, echoed back
