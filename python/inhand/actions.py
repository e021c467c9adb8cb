"""The atomic in-hand actions plans name and reports may give (`policies/data/actions.toml`).

An action's wire code is its position in `ACTION_NAMES`, from 1; `tests/test_refusals.py`
holds this list to the Rust library's (`schemas/refusals.json`, "action_names").
"""

from __future__ import annotations

from typing import Sequence

ACTION_NAMES = (
    "open-close", "synergy-gait", "translate-y", "rotate-x", "rotate-y", "rotate-z",
    "gravity-rotate", "finger-gait-thumb", "finger-gait-index", "finger-gait-middle",
    "finger-gait-ring", "finger-gait-little", "roll", "slide",
)

#: The most actions one step's sequence has.
MAX_SEQUENCE_ACTIONS = 4


def action_codes(names: Sequence[str]) -> bytes:
    """The wire codes of a sequence of action names, padded with zeros; raises
    ValueError, in the Rust library's words, for an unknown name or too many."""
    codes = []
    for name in names:
        if name not in ACTION_NAMES:
            raise ValueError(f"unknown action '{name}': `inhand hands` lists the action library")
        codes.append(ACTION_NAMES.index(name) + 1)
    if len(codes) > MAX_SEQUENCE_ACTIONS:
        text = ",".join(names)
        raise ValueError(f"action sequence '{text}' has {len(codes)} actions, at most {MAX_SEQUENCE_ACTIONS}")
    return bytes(codes + [0] * (MAX_SEQUENCE_ACTIONS - len(codes)))
