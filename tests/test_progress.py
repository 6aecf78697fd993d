"""Progress on stderr: a bar on a terminal, one line per segment elsewhere, none when quiet."""

from __future__ import annotations

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios

import pytest

from hyperjump.planner.progress import ProgressMessage
from tests.paths import BATON

#: A hang detector for the subprocess (s): the plan takes a few seconds.
TIMEOUT = 300


def _plan_stderr(tmp_path, terminal: bool, *extra: str) -> str:
    argv = [sys.executable, "-m", "hyperjump", "plan", str(BATON), "--out", "p.csv", *extra]
    if not terminal:
        done = subprocess.run(
            argv, cwd=tmp_path, capture_output=True, text=True, timeout=TIMEOUT, check=False
        )
        assert done.returncode == 0, done.stderr
        return done.stderr
    leader, follower = pty.openpty()
    # a terminal 100 columns wide (a fresh pty may say 0: tqdm then draws no bar)
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    process = subprocess.Popen(
        argv, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=follower, stdin=subprocess.DEVNULL
    )
    os.close(follower)
    chunks = []
    while True:
        ready, _, _ = select.select([leader], [], [], TIMEOUT)
        assert ready, "no output from the plan within the timeout"
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the follower end closed: the process is done
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(leader)
    assert process.wait(timeout=TIMEOUT) == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_a_terminal_shows_a_bar_with_segments_and_jumps(tmp_path):
    err = _plan_stderr(tmp_path, terminal=True)
    assert "100%|" in err
    assert "segments 6, jumps 3" in err
    assert "hyperjump: segment 1: velocity" not in err  # the segments are in the bar, not lines
    # smoothing has no position on the path: a line per velocity segment above the bar
    assert err.count("smoothed, at rest at both ends") == 3


@pytest.mark.slow
def test_without_a_terminal_each_segment_is_a_line(tmp_path):
    err = _plan_stderr(tmp_path, terminal=False)
    lines = [line for line in err.splitlines() if line.startswith("hyperjump: segment")]
    assert len(lines) == 6 + 3  # six segments, then smoothing each velocity segment
    assert all("smoothed" in line for line in lines[6:])
    assert "%|" not in err


@pytest.mark.slow
def test_quiet_prints_nothing(tmp_path):
    assert _plan_stderr(tmp_path, False, "--quiet") == ""


def test_a_progress_message_is_its_line_and_clamps_its_fraction():
    message = ProgressMessage("segment 2: jump of f3", 1.0000000001, 2, 1)
    assert message == "segment 2: jump of f3"
    assert f"hyperjump: {message}" == "hyperjump: segment 2: jump of f3"
    assert (message.fraction, message.segments, message.jumps) == (1.0, 2, 1)
