"""The ctypes structures are laid out as the Rust types are (`schemas/layout.json`,
which a Rust test keeps equal to the types)."""

import ctypes
import json
import keyword
from pathlib import Path

from inhand import _wire

LAYOUT = json.loads((Path(__file__).resolve().parents[2] / "schemas" / "layout.json").read_text())


def test_every_payload_has_the_rust_size_alignment_and_field_offsets():
    assert _wire.SCHEMA_VERSION == LAYOUT["schema_version"]
    names = {t["type_name"] for t in LAYOUT["types"]}
    assert set(_wire.BY_TYPE_NAME) == names
    for t in LAYOUT["types"]:
        cls = _wire.BY_TYPE_NAME[t["type_name"]]
        assert cls.type_name() == t["type_name"]
        assert ctypes.sizeof(cls) == t["size"], t["type_name"]
        assert ctypes.alignment(cls) == t["align"], t["type_name"]
        fields = [f[0] for f in cls._fields_]
        expected = [f["name"] + ("_" if keyword.iskeyword(f["name"]) else "") for f in t["fields"]]
        assert fields == expected, t["type_name"]
        for f, name in zip(t["fields"], expected):
            descriptor = getattr(cls, name)
            assert (descriptor.offset, descriptor.size) == (f["offset"], f["size"]), (t["type_name"], name)


def test_the_user_header_is_16_bytes():
    assert ctypes.sizeof(_wire.U128) == LAYOUT["user_header"]["size"]
    assert _wire.U128.type_name() == LAYOUT["user_header"]["type_name"]
