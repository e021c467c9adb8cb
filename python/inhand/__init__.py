"""inhand: grasp-sequence planning for robot hands, from Python.

A client of the `inhandd` daemon over iceoryx2 shared memory (the same services the
Rust client uses)::

    import inhand
    client = inhand.Client("inhand")
    plan = client.plan("test tube", "prismatic-2-finger", "fixed-hook").value
    print(plan.grasps, plan.probability)   # [8, 6, 22, 2, 15] 0.4096...
    print(plan.actions)   # [['synergy-gait'], ['finger-gait-thumb'], ['open-close'], ...]
"""

from .actions import ACTION_NAMES
from .client import METHODS, Client
from .errors import Busy, InhandError, Rejected, Timeout, Unavailable, WindowFull
from .stream import MAX_STREAM_BATCH, OutcomeStream
from .policies import Policies, Tables
from .poses import POSE_CLASSES
from .results import (
    Answer,
    Classification,
    CloudFit,
    Demonstrations,
    FleetPeer,
    Imported,
    ImportedOrigin,
    Model,
    Plan,
    PosedPlan,
    Ranked,
    Stats,
)
from .updates import ModelUpdate, ModelUpdates

__all__ = [
    "CloudFit",
    "ACTION_NAMES",
    "Answer",
    "Busy",
    "Classification",
    "Client",
    "Demonstrations",
    "FleetPeer",
    "Imported",
    "ImportedOrigin",
    "InhandError",
    "METHODS",
    "Model",
    "ModelUpdate",
    "ModelUpdates",
    "Plan",
    "Policies",
    "POSE_CLASSES",
    "PosedPlan",
    "Ranked",
    "Rejected",
    "Stats",
    "Tables",
    "Timeout",
    "Unavailable",
    "WindowFull",
    "OutcomeStream",
    "MAX_STREAM_BATCH",
]
