"""Starts real `inhandd` processes (the repo's debug build) with unique prefixes and
state directories, and stops them after each test."""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("INHAND_TARGET", REPO / "target" / "debug"))
_counter = 0


def binary(name: str) -> Path:
    path = TARGET / name
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `cargo build --workspace --bins`")
    return path


class Daemon:
    """A running inhandd on its own prefix and state directory."""

    def __init__(self, tmp: Path, config: str = "") -> None:
        global _counter
        _counter += 1
        self.prefix = f"inhand-pytest-{os.getpid()}-{_counter}"
        tmp.mkdir(parents=True, exist_ok=True)
        self.state = tmp / "state"
        self.log = tmp / "inhandd.log"
        self.config = tmp / "inhandd.toml"
        self.config.write_text(config)
        self.process: subprocess.Popen | None = None
        self.start()

    def start(self) -> None:
        with open(self.log, "ab") as log:
            self.process = subprocess.Popen(
                [
                    str(binary("inhandd")), "--config", str(self.config), "--service-prefix", self.prefix,
                    "--state-dir", str(self.state), "--mode", "adaptive",
                ],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
            )
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            probe = subprocess.run([str(binary("inhand")), "--service-prefix", self.prefix, "stats"], capture_output=True)
            if probe.returncode == 0:
                return
            if self.process.poll() is not None:
                pytest.fail(f"inhandd exited early: {self.log.read_text()}")
            time.sleep(0.05)
        pytest.fail(f"inhandd did not answer within 30 s: {self.log.read_text()}")

    def stop(self) -> None:
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None


@pytest.fixture
def daemon():
    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(Path(tmp))
        try:
            yield d
        finally:
            d.stop()


@pytest.fixture
def start_daemon():
    """Starts daemons with a given configuration (TOML text); all stop after the test."""
    with tempfile.TemporaryDirectory() as tmp:
        started: list[Daemon] = []

        def start(config: str = "") -> Daemon:
            d = Daemon(Path(tmp) / str(len(started)), config)
            started.append(d)
            return d

        try:
            yield start
        finally:
            for d in started:
                d.stop()


@pytest.fixture(scope="module")
def daemon_client():
    """One client of one daemon shared by a module's tests (for many small lookups)."""
    import inhand

    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(Path(tmp))
        try:
            yield inhand.Client(d.prefix)
        finally:
            d.stop()
