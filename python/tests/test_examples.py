"""Each example runs against a real daemon and says what it did."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(
    "example, says",
    [("replan.py", "after a slip into 9"), ("rank_candidates.py", "candidate"), ("executor.py", "events folded: 21")],
)
def test_example_runs(daemon, example, says):
    out = subprocess.run([sys.executable, str(EXAMPLES / example), daemon.prefix], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert says in out.stdout, out.stdout
