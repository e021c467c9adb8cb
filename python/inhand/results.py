"""What the client's calls return: plain typed records."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(slots=True)
class Plan:
    """A grasp sequence and its success probability (an unreachable task: no grasps)."""

    grasps: list[int]
    probability: float
    step_probabilities: list[float] = field(default_factory=list)
    #: Each step's action sequence, by action name (empty where the hand offers none).
    actions: list[list[str]] = field(default_factory=list)

    @property
    def reachable(self) -> bool:
        """Whether the task grasp is reached within the horizon."""
        return bool(self.grasps)


@dataclass(slots=True)
class PosedPlan:
    """A sequence over grasps and hand-object poses (an unreachable task: no states).

    Each state is `(grasp id, pose number)`, pose numbers counting from 1 in the order
    the object's pose classes are listed (`inhand --json plan --from 8@... ` prints
    them as `"poses"`)."""

    states: list[tuple[int, int]]
    probability: float
    step_probabilities: list[float] = field(default_factory=list)
    #: Each step's action sequence, by action name: a rotation for a pose change.
    actions: list[list[str]] = field(default_factory=list)
    #: The object class's number of pose classes.
    pose_classes: int = 1
    #: The pose the start was taken in (the one asked, or the class's default).
    start_pose: int = 1
    #: The object class's pose class names, in number order (`inhand.POSE_CLASSES`);
    #: empty when the daemon serves other classes (a `poses_file` of its own).
    pose_names: list[str] = field(default_factory=list)

    @property
    def reachable(self) -> bool:
        """Whether the task is reached within the horizon."""
        return bool(self.states)

    @property
    def labels(self) -> list[str]:
        """The states as `inhand` prints them, `"14@along+"` (`"14@3"` without names)."""
        def pose(p: int) -> str:
            return self.pose_names[p - 1] if 0 < p <= len(self.pose_names) else str(p)

        return [f"{g}@{pose(p)}" for g, p in self.states]


@dataclass(slots=True)
class Answer:
    """A value and the model generation it was computed on."""

    value: object
    generation: int


@dataclass(slots=True, eq=False, repr=False)
class Ranked:
    """One ranked candidate: what was sent (grasp, quality, id), whether the method
    selected it, its relevance (the success probability of reaching the task from it),
    its merged score and its `plan`.

    The plan is decoded from the answer when first read: most callers read the best
    candidate's only, and decoding all of them would cost more than the round trip.
    """

    grasp: int
    quality: float | None
    id: int | None
    selected: bool
    relevance: float
    score: float
    _answer: bytes
    _at: int
    _plan: Plan | None = None

    @property
    def plan(self) -> Plan:
        """The most likely grasp sequence from this candidate to the task."""
        if self._plan is None:
            from ._views import plan_at

            self._plan = plan_at(self._answer, self._at)
        return self._plan

    def _key(self) -> tuple:
        return (self.grasp, self.quality, self.id, self.selected, self.relevance, self.score, self.plan)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Ranked) and self._key() == other._key()

    def __repr__(self) -> str:
        return (
            f"Ranked(grasp={self.grasp}, quality={self.quality}, id={self.id}, selected={self.selected}, "
            f"relevance={self.relevance}, score={self.score}, plan={self.plan})"
        )


@dataclass(frozen=True)
class Classification:
    """The most probable object class (its index), the object a plan for the cylinder
    uses (the class's first object), and the posterior of every class."""

    class_index: int
    object: int
    posterior: list[float]


@dataclass(frozen=True)
class CloudFit:
    """A point cloud's cylinder (`Client.classify_cloud`) and its class.

    `method` is "cylinder" (fitted to the surface) or "approximation" (no cylinder
    fits: Table 4.4's cylinder of the cloud's extents); `rms_mm`, `inlier_fraction`
    and `arc_degrees` say how well the best cylinder fitted."""

    method: str
    diameter_mm: float
    length_mm: float
    axis: tuple[float, float, float]
    centre_mm: tuple[float, float, float]
    rms_mm: float
    inlier_fraction: float
    arc_degrees: float
    classification: Classification


@dataclass(frozen=True)
class Stats:
    """What the daemon reports about itself."""

    generation: int
    pid: int
    uptime_s: float
    events_folded: int
    last_sequence: int
    queue_depth: int
    object_count: int
    horizon: int
    serving_mode: int
    #: Requests answered, by kind (`plan`, `alternatives`, `classify-cloud`, ...), every
    #: status together, for every kind the daemon counts.
    requests: dict[str, int] = field(default_factory=dict)
    #: Allocations the daemon counted on its request thread (expected 0).
    hot_path_allocations: int = 0


@dataclass(frozen=True)
class Model:
    """The learned transition model: `p[object][from - 1][to - 1]` is the success
    probability of the transition (the prior where nothing was learned), `attempts` and
    `successes` the trials behind it (this robot's and imported), as nested lists, or
    numpy arrays of shape (objects, 33, 33) when numpy is installed."""

    generation: int
    prior_weight: float
    horizon: int
    #: The objects' names, by id.
    objects: list[str]
    grasps: list[str]
    p: object
    attempts: object
    successes: object
    #: This robot's own trials only (what an export carries), same shape.
    own_attempts: object = None
    own_successes: object = None
    #: This robot's 128-bit origin id.
    origin: int = 0
    #: The last sequence number of its log.
    last_sequence: int = 0
    #: The fingerprint of the taxonomy and object classes its counts index.
    catalog_fingerprint: int = 0
    #: The class slugs, by class index.
    classes: list[str] = field(default_factory=list)
    #: Per object id, its class index.
    object_class: list[int] = field(default_factory=list)
    #: k: the strength, in imaginary trials, of an object's class pool.
    pool_strength: float = 0.0


def cube(flat, objects: int, grasps: int):
    n = objects * grasps * grasps
    try:
        import numpy  # optional

        return numpy.array(flat[:n]).reshape(objects, grasps, grasps)
    except ImportError:
        return [
            [list(flat[(m * grasps + i) * grasps : (m * grasps + i + 1) * grasps]) for i in range(grasps)]
            for m in range(objects)
        ]


@dataclass(frozen=True)
class Demonstrations:
    """An object's demonstration counts: `counts[task - 1][state - 1][action - 1]` is
    how often a person in `state`, on the way to `task`, went to `action` (nested
    lists, or a numpy array of shape (33, 33, 33) when numpy is installed)."""

    generation: int
    object: int
    transitions: int
    policy_prior_weight: float
    counts: object


@dataclass(frozen=True)
class ImportedOrigin:
    """A robot this model imported counts from."""

    origin: int
    last: int
    attempts: int
    transitions: int
    #: When it was last imported while the daemon ran, ns since the epoch (0: before).
    imported_unix_ns: int


@dataclass(frozen=True)
class FleetPeer:
    """A robot of the fleet, as the bridge beside the daemon sees it."""

    origin: int
    name: str
    published_last: int
    seen_unix_ns: int
    present: bool
    own: bool


@dataclass(frozen=True)
class Imported:
    """What merging another robot's counts did."""

    generation: int
    #: Counts were added (False: that export, or a newer one, was already in).
    added: bool
    transitions: int
    imported_last: int
