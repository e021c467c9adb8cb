"""The daemon's names: grasps and object classes resolved against its own catalog (read
once from its model endpoint), as `inhand` resolves them. A part of `Client`, kept
apart so the client's file is its calls."""

from __future__ import annotations

import ctypes
from typing import Union

from . import _refusals as r
from .errors import Rejected

GraspLike = Union[int, str]
ObjectLike = Union[int, str, tuple]


def _nothing(mem) -> None:
    """The fill of a request with no fields besides its header."""


def _text(name: ctypes.Array) -> str:
    return bytes(name).split(b"\0", 1)[0].decode("utf-8")


class CatalogNames:
    """Name resolution for `Client` (which provides `_call`, `_check`, `classify` and
    the `_catalog` cache)."""

    _catalog: tuple[dict[str, int], dict[str, int], list[str], tuple[int, int]] | None

    def _names(self) -> tuple[dict[str, int], dict[str, int], list[str], tuple[int, int]]:
        """The daemon's catalog: grasp slugs, object keys (class and member slugs), the
        class slugs in order, and its size (grasps, objects)."""
        if self._catalog is None:
            head, model = self._call("model", _nothing)
            self._check(head, "model", {})
            grasps = {_text(model.grasp_slugs[i]): i + 1 for i in range(model.grasp_count)}
            classes = [_text(model.object_slugs[i]) for i in range(model.object_count)]
            objects = {slug: i for i, slug in enumerate(classes)}
            for i in range(model.member_count):
                objects.setdefault(r.slugify(_text(model.members[i])), model.member_class[i])
            self._catalog = (grasps, objects, classes, (model.grasp_count, model.object_count))
        return self._catalog

    def _size(self) -> tuple[int, int]:
        return self._names()[3]

    def grasp(self, grasp: GraspLike) -> int:
        """A grasp id from an id (sent as given; the daemon judges it) or a name or
        number as text, resolved against the daemon's catalog as `inhand` resolves it."""
        if isinstance(grasp, bool) or not isinstance(grasp, (int, str)):
            raise TypeError(f"a grasp is an id (int) or a name (str), not {grasp!r}")
        if isinstance(grasp, int):
            return grasp
        slugs = self._names()[0]
        key = r.grasp_key(grasp)
        found = (key if 1 <= key <= len(slugs) else None) if isinstance(key, int) else slugs.get(key)
        if found is None:
            raise Rejected("grasp", 0, grasp, r.unknown_grasp(grasp, len(slugs)))
        return found

    def object(self, obj: ObjectLike) -> int:
        """An object class index from an index (sent as given), a class or member name,
        or `(diameter_mm, length_mm)` (classified by the daemon)."""
        if isinstance(obj, tuple):
            if len(obj) != 2:
                raise TypeError(f"an object given by its dimensions is (diameter_mm, length_mm), not {obj!r}")
            return self.classify(*obj).object
        if isinstance(obj, bool) or not isinstance(obj, (int, str)):
            raise TypeError(f"an object is a class index (int), a name (str) or (diameter_mm, length_mm), not {obj!r}")
        if isinstance(obj, int):
            return obj
        _, objects, classes, _ = self._names()
        key = r.object_key(obj)
        found = None if key is None else objects.get(key)
        if found is None:
            raise Rejected("object", 0, obj, r.unknown_object(obj, classes))
        return found

