# A new model generation (topic `model_updates`).
uint64 generation              # answers carry it; grows with every learned event
string model_fingerprint       # 16 hex digits; equal models, equal fingerprints
string[] changed_objects       # objects whose probabilities changed (those tried and
                               # their class-mates, who pool with them)
