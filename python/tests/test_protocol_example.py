"""PROTOCOL.md's worked Python example runs, as written, against a real daemon."""

import os
import re
import subprocess
import sys
from pathlib import Path

PROTOCOL = Path(__file__).resolve().parents[2] / "schemas" / "PROTOCOL.md"


def test_the_worked_example_plans_the_pipette_case(daemon):
    blocks = re.findall(r"```python\n(.*?)```", PROTOCOL.read_text(), re.S)
    assert len(blocks) == 1, "PROTOCOL.md has one Python example"
    env = dict(os.environ, INHAND_PREFIX=daemon.prefix)
    out = subprocess.run([sys.executable, "-c", blocks[0]], capture_output=True, text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("[8, 6, 22, 2, 15] 0.4096"), out.stdout
