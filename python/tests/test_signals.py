"""Ctrl-C reaches a long call within a fraction of a second (batches between blocks of
rows, `sample_theorem1` every 4,096 samples), and payload names are checked like link
names."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Any, Callable

import pytest

import opspace
from conftest import ROBOTS, nine


class Interrupted(Exception):
    """What the test's SIGINT handler raises (not KeyboardInterrupt, which would end the
    whole test session if it arrived after the call)."""


def interrupted_within(call: Callable[[], Any], delay: float = 0.3) -> float:
    """Seconds from the start of `call` until a SIGINT sent after `delay` stopped it."""

    def handler(signum: int, frame: Any) -> None:
        raise Interrupted()

    old = signal.signal(signal.SIGINT, handler)
    # Sent by another process, as a terminal does: a thread of this one could not run
    # while a call holds the GIL.
    killer = subprocess.Popen(["sh", "-c", f"sleep {delay}; kill -INT {os.getpid()}"])
    t0 = time.perf_counter()
    try:
        with pytest.raises(Interrupted):
            call()
        return time.perf_counter() - t0
    finally:
        killer.wait()
        signal.signal(signal.SIGINT, old)


def test_ctrl_c_stops_a_long_batch_and_a_long_sampling() -> None:
    talos = opspace.Model.from_urdf(ROBOTS / "talos.urdf")
    qs = talos.random_configuration(1, 1_000_000)
    assert interrupted_within(lambda: talos.task_inertia_batch(qs, "gripper_left_base_link")) < 5.0
    m9 = nine()
    mm = opspace.MacroMini(m9, "tool", "mini_joint1")
    assert interrupted_within(lambda: mm.sample_theorem1(3_000_000)) < 5.0
    qs9 = m9.random_configuration(2, 2_000_000)
    assert interrupted_within(lambda: mm.analyze_batch(qs9)) < 5.0


def test_payload_names_are_checked_like_link_names() -> None:
    m = nine()
    for bad in ["", "a\x00b", "line\nbreak"]:
        with pytest.raises(opspace.Error, match="name"):
            m.with_payload("tool", 0.5, name=bad)
