"""The shipped hand-object pose classes of each object class (`policies/data/poses.toml`).

A pose class's number on the wire is its position in its class's list, from 1;
`tests/test_refusals.py` holds this table to the Rust catalog's (`schemas/refusals.json`,
"pose_classes"). A daemon started with a `planner.poses_file` of its own has other
classes: give it pose numbers, not names (the client checks the count it answers).
"""

from __future__ import annotations

#: Where an elongated object's axis points, with its sign.
AXIS = (
    "across+", "across-", "along+", "along-", "normal+", "normal-",
)

#: Where a box's top and front point.
BOX = (
    "across+.along+", "across+.along-", "across+.normal+", "across+.normal-",
    "across-.along+", "across-.along-", "across-.normal+", "across-.normal-",
    "along+.across+", "along+.across-", "along+.normal+", "along+.normal-",
    "along-.across+", "along-.across-", "along-.normal+", "along-.normal-",
    "normal+.across+", "normal+.across-", "normal+.along+", "normal+.along-",
    "normal-.across+", "normal-.across-", "normal-.along+", "normal-.along-",
)

#: Per object class slug, its pose classes in order.
POSE_CLASSES: dict[str, tuple[str, ...]] = {
    "key": AXIS,
    "mug-handle": AXIS,
    "pen": AXIS,
    "ladle": AXIS,
    "mug-body": AXIS,
    "phone": BOX,
    "orange": ("any",),
    "book": BOX,
    "bottle": AXIS,
}


def pose_number(slug: str, pose: int | str, what: str) -> int:
    """The wire number (from 1) of `pose` of class `slug`: a number as given, or a
    name looked up in `POSE_CLASSES`; raises ValueError naming the classes."""
    if isinstance(pose, bool) or not isinstance(pose, (int, str)):
        raise TypeError(f"{what}: a pose class is a number (from 1) or a name, not {pose!r}")
    if isinstance(pose, int):
        return pose
    names = POSE_CLASSES.get(slug, ("any",))
    if pose not in names:
        raise ValueError(f"{what} '{pose}' is not one of the {slug}'s pose classes ({', '.join(names)})")
    return names.index(pose) + 1
