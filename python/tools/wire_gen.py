"""Writes `inhand/_wire.py` from `schemas/layout.json` (which a Rust test keeps equal to
the wire types): `python tools/wire_gen.py` after blessing a layout change.
`tests/test_layout.py` fails when the file in the tree is not what this writes."""

from __future__ import annotations

import json
import keyword
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "schemas" / "layout.json"
TARGET = ROOT / "python" / "inhand" / "_wire.py"

SCALARS = {"u8": "ctypes.c_uint8", "u16": "ctypes.c_uint16", "u32": "ctypes.c_uint32", "u64": "ctypes.c_uint64", "f32": "ctypes.c_float", "f64": "ctypes.c_double"}

HEAD = '''"""The wire payloads as ctypes structures, laid out as `schemas/layout.json` says.

Written from that file by `tools/wire_gen.py`; `tests/test_layout.py` fails when the two
differ (a field renamed, moved or resized on the Rust side). Each structure reports its
iceoryx2 type name, which iceoryx2 compares with the daemon's along with size and
alignment. A field named like a Python keyword gets a trailing underscore (`from_`).
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

SCHEMA_VERSION = {version}


class U128(ctypes.Structure):
    """The request user header: a listener id (0: the client polls), as two words."""

    _fields_ = [("lo", ctypes.c_uint64), ("hi", ctypes.c_uint64)]

    @staticmethod
    def type_name() -> str:
        return "u128"
'''


def ctype(wire: str, classes: dict[str, str]) -> str:
    """A layout type (`u32`, `[u32; 16]`, `[[u8; 32]; 33]`, a type name) as ctypes."""
    m = re.fullmatch(r"\[(.*); (\d+)\]", wire)
    if m:
        return f"({ctype(m.group(1), classes)} * {m.group(2)})"
    return SCALARS.get(wire) or classes[wire]


def ordered(types: list[dict]) -> list[dict]:
    """The layout's order, each type after the types its fields use."""
    by_name = {t["type_name"]: t for t in types}
    done: list[dict] = []

    def visit(t: dict) -> None:
        if t in done:
            return
        for f in t["fields"]:
            used = f["type"]
            while m := re.fullmatch(r"\[(.*); \d+\]", used):
                used = m.group(1)
            if used in by_name:
                visit(by_name[used])
        done.append(t)

    for t in types:
        visit(t)
    return done


def generate(layout: dict) -> str:
    classes = {t["type_name"]: t["rust"] for t in layout["types"]}
    out = [HEAD.format(version=layout["schema_version"])]
    for t in ordered(layout["types"]):
        fields = "\n".join(
            f'        ("{f["name"] + ("_" if keyword.iskeyword(f["name"]) else "")}", {ctype(f["type"], classes)}),'
            for f in t["fields"]
        )
        out.append(
            f'''

class {t["rust"]}(ctypes.Structure):
    """`{t["type_name"]}` ({t["size"]} bytes)."""

    _fields_ = [
{fields}
    ]

    @staticmethod
    def type_name() -> str:
        return "{t["type_name"]}"
'''
        )
    entries = "\n".join(f'    "{t["type_name"]}": {t["rust"]},' for t in layout["types"])
    classes = {t["type_name"]: t["rust"] for t in layout["types"]}
    endpoints = "\n".join(
        f'    "{e["service"]}": Endpoint("{e["service"]}", {classes[e["request"]]}, {classes[e["response"]]}, '
        f'"{e["runs"]}", {repr(e["wake"]) if e["wake"] else None}, {e["kind"]}),'.replace("'", '"')
        for e in layout["endpoints"]
    )
    kinds = "\n".join(f'    {k["code"]}: "{k["name"]}",' for k in layout["kinds"])
    out.append(
        f'''

#: Every payload structure, by iceoryx2 type name.
BY_TYPE_NAME: dict[str, type[ctypes.Structure]] = {{
{entries}
}}


class Endpoint(NamedTuple):
    """One endpoint of the contract's list: its service (`P/<service>`), payloads, the
    daemon thread that serves it, the event service to notify after sending (`None`:
    the bridge polls; `wake-server` is not notified when the daemon spins), and the
    request kind `stats` counts it as."""

    service: str
    request: type[ctypes.Structure]
    response: type[ctypes.Structure]
    runs: str
    wake: str | None
    kind: int


#: Every endpoint, by service name, in the list's order.
ENDPOINTS: dict[str, Endpoint] = {{
{endpoints}
}}

#: The request kinds `stats` counts, by code.
KINDS: dict[int, str] = {{
{kinds}
}}

#: Kinds the statistics' arrays hold.
MAX_KINDS = {layout["max_kinds"]}
'''
    )
    return "".join(out)


if __name__ == "__main__":
    text = generate(json.loads(LAYOUT.read_text()))
    if sys.argv[1:] == ["--check"]:
        sys.exit(0 if TARGET.read_text() == text else 1)
    TARGET.write_text(text)
