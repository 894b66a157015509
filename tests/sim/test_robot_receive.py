"""SimRobot.receive: commands split across writes, repeated byte strings, cut points."""

from __future__ import annotations

from itertools import pairwise

from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.oi.command_base import encode
from btheta_daemon.oi.commands import DriveDirect, Sensors
from tests.sim.test_robot_support import safe_robot


def _drives() -> bytes:
    return b"".join(encode(c) for c in (DriveDirect(100, 100), DriveDirect(-50, 80),
                                         DriveDirect(100, 100), Sensors(7)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, len(_drives())), max_size=6), st.integers(1, 3))
def test_any_cutting_of_the_bytes_obeys_the_same_commands(cuts: list[int],
                                                           repeats: int) -> None:
    whole, pieces = safe_robot(), safe_robot()
    data = _drives()
    bounds = [0, *sorted(cuts), len(data)]
    for _ in range(repeats):  # the same byte strings again come from the decode cache
        whole.receive(data)
        for a, b in pairwise(bounds):
            pieces.receive(data[a:b])
        for _ in range(5):
            whole.advance()
            pieces.advance()
    assert pieces.read_output() == whole.read_output() != b""
    assert pieces.true_pose == whole.true_pose
    assert pieces.body.target == whole.body.target
