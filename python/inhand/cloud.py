"""Point clouds for `Client.classify_cloud`: a numpy array (or any float32 buffer of
shape (n, 3), or a sequence of (x, y, z)) as the bytes the daemon's
`P/classify-cloud` request carries, without a per-point Python loop for arrays; and
the Rust client's sentences for the clouds the daemon refuses."""

from __future__ import annotations

import array
import itertools
import math
import sys
from . import _refusals as r

#: Most points a cloud may have (`inhand_policies::MAX_CLOUD_POINTS`).
MAX_CLOUD_POINTS = 65_536
#: Fewest points a cylinder is fitted to.
MIN_CLOUD_POINTS = 20


def cloud_buffer(points: object) -> tuple[memoryview, int]:
    """The points as a C-contiguous float32 buffer of x, y, z triples, and their count.

    A numpy array of any float dtype is converted by numpy (one call); another buffer
    of float32 with shape (n, 3) is used as it is; a sequence of triples is packed by
    `array` (C code)."""
    np = sys.modules.get("numpy")
    if np is not None and isinstance(points, np.ndarray):
        if points.ndim != 2 or points.shape[1] != 3:
            raise TypeError(f"a cloud is an (n, 3) array of x, y, z; this one has shape {points.shape}")
        flat = np.ascontiguousarray(points, dtype=np.float32)
        return memoryview(flat).cast("B"), int(flat.shape[0])
    try:
        view = memoryview(points)  # type: ignore[arg-type]
    except TypeError:
        view = None
    if view is not None:
        if view.format not in ("f", "<f", "=f") or view.ndim != 2 or view.shape[1] != 3 or not view.c_contiguous:
            raise TypeError("a cloud buffer is C-contiguous float32 of shape (n, 3); convert it (numpy.float32)")
        return view.cast("B"), int(view.shape[0])
    packed = array.array("f", itertools.chain.from_iterable(points))  # type: ignore[arg-type]
    if len(packed) % 3:
        raise TypeError("a cloud is a sequence of (x, y, z) triples")
    return memoryview(packed).cast("B"), len(packed) // 3


def point_at(buffer: memoryview, index: int) -> tuple[float, float, float]:
    """Point `index` of a cloud buffer."""
    x, y, z = buffer[12 * index : 12 * index + 12].cast("f")
    return x, y, z


def span(buffer: memoryview, count: int) -> float:
    """The diagonal of the cloud's bounding box (as `inhand_policies::cloud_span`)."""
    values = buffer[: 12 * count].cast("f")
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    for k, v in enumerate(values):
        lo[k % 3] = min(lo[k % 3], v)
        hi[k % 3] = max(hi[k % 3], v)
    return math.sqrt(sum((h - l) ** 2 for h, l in zip(hi, lo))) if count else 0.0


def rust_f32(x: float) -> str:
    """An f32 as Rust's `{}` prints it (shortest repr that round-trips in f32)."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    f = array.array("f", [x])[0]
    for digits in range(1, 10):
        text = f"{f:.{digits}g}"
        if array.array("f", [float(text)])[0] == f:
            break
    value = float(text)
    return r.rust_float(value)


def too_many(count: int) -> str:
    return f"{count} points: at most {MAX_CLOUD_POINTS} per cloud (subsample it first)"


def sentence(buffer: memoryview, count: int, rejection: r.Rejection) -> str:
    """What the Rust client says about a refused cloud (`CloudError`'s words)."""
    status, field, index = rejection
    if field == r.F_POINT_COUNT and status == r.CAPACITY_EXCEEDED:
        return too_many(count)
    if field == r.F_POINT_COUNT:
        return f"{count} points: at least {MIN_CLOUD_POINTS} are needed to fit a cylinder"
    if field == r.F_POINTS and 0 <= index < count:
        p = point_at(buffer, index)
        if not all(math.isfinite(c) for c in p):
            return f"point {index} is not finite: ({', '.join(rust_f32(c) for c in p)})"
        if index == 0:
            return (
                f"the points span {span(buffer, count):.3f} mm across: too small to fit an object "
                "(in metres? give millimetres: `inhand classify --units m` converts)"
            )
    return r.bare(rejection)

