"""The daemon's names: grasps and objects resolved against its own catalog (read once
from its model endpoint), as `inhand` resolves them. A part of `Client`, kept apart so
the client's file is its calls."""

from __future__ import annotations

import ctypes
from typing import NamedTuple, Union

from . import _refusals as r
from .errors import Rejected

GraspLike = Union[int, str]
ObjectLike = Union[int, str, tuple]


def _nothing(mem) -> None:
    """The fill of a request with no fields besides its header."""


def _text(name: ctypes.Array) -> str:
    return bytes(name).split(b"\0", 1)[0].decode("utf-8")


class Names(NamedTuple):
    """A daemon's catalog as the client resolves names against it."""

    #: Grasp slug -> id.
    grasps: dict[str, int]
    #: Object name slug -> object id.
    objects: dict[str, int]
    #: Class slugs, by class index.
    classes: list[str]
    #: Per object id, its class index.
    object_class: list[int]
    #: Object names, by id.
    object_names: list[str]
    #: (grasps, objects).
    size: tuple[int, int]


class CatalogNames:
    """Name resolution for `Client` (which provides `_call`, `_check`, `classify` and
    the `_catalog` cache)."""

    _catalog: Names | None

    def _names(self) -> Names:
        """The daemon's catalog: grasp slugs, object names and their classes."""
        if self._catalog is None:
            head, model = self._call("model", _nothing)
            self._check(head, "model", {})
            grasps = {_text(model.grasp_slugs[i]): i + 1 for i in range(model.grasp_count)}
            classes = [_text(model.class_slugs[i]) for i in range(model.class_count)]
            names = [_text(model.object_names[i]) for i in range(model.object_count)]
            objects = {r.slugify(name): i for i, name in enumerate(names)}
            object_class = [model.object_class[i] for i in range(model.object_count)]
            size = (model.grasp_count, model.object_count)
            self._catalog = Names(grasps, objects, classes, object_class, names, size)
        return self._catalog

    def first_object(self, class_index: int) -> int:
        """The first object of a class (the one named as the class in the shipped
        catalog): what a cylinder classified into the class plans as."""
        names = self._names()
        return next((i for i, c in enumerate(names.object_class) if c == class_index), class_index)

    def _size(self) -> tuple[int, int]:
        return self._names().size

    def grasp(self, grasp: GraspLike) -> int:
        """A grasp id from an id (sent as given; the daemon judges it) or a name or
        number as text, resolved against the daemon's catalog as `inhand` resolves it."""
        if isinstance(grasp, bool) or not isinstance(grasp, (int, str)):
            raise TypeError(f"a grasp is an id (int) or a name (str), not {grasp!r}")
        if isinstance(grasp, int):
            return grasp
        slugs = self._names().grasps
        key = r.grasp_key(grasp)
        found = (key if 1 <= key <= len(slugs) else None) if isinstance(key, int) else slugs.get(key)
        if found is None:
            raise Rejected("grasp", 0, grasp, r.unknown_grasp(grasp, len(slugs)))
        return found

    def object(self, obj: ObjectLike) -> int:
        """An object id from an id (sent as given), an object's name, or
        `(diameter_mm, length_mm)` (classified by the daemon; the class's first
        object)."""
        if isinstance(obj, tuple):
            if len(obj) != 2:
                raise TypeError(f"an object given by its dimensions is (diameter_mm, length_mm), not {obj!r}")
            return self.classify(*obj).object
        if isinstance(obj, bool) or not isinstance(obj, (int, str)):
            raise TypeError(f"an object is an id (int), a name (str) or (diameter_mm, length_mm), not {obj!r}")
        if isinstance(obj, int):
            return obj
        names = self._names()
        key = r.object_key(obj)
        found = None if key is None else names.objects.get(key)
        if found is None:
            members = {
                slug: [n for n, c in zip(names.object_names, names.object_class) if c == k]
                for k, slug in enumerate(names.classes)
            }
            raise Rejected("object", 0, obj, r.unknown_object(obj, key, members))
        return found

