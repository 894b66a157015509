"""The precompiled per-frame encoders write exactly what json.dumps of the builders writes."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.daemon import messages
from btheta_daemon.daemon.errors import LogWriteError
from btheta_daemon.oi.packets import PACKETS

_NAMES = {pid: spec.name for pid, spec in PACKETS.items()}
_times = st.floats(min_value=0.0, max_value=1e6, allow_nan=False)
_coords = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(_times, st.dictionaries(st.integers(0, 120), st.integers(-40000, 70000) | st.booleans(),
                               min_size=1, max_size=30))
def test_sensors_encoder_matches_the_builder(t: float, values: dict[int, int]) -> None:
    names = {**_NAMES, 7: "same", 9: "same", 100: "odd%name\"é"}
    encoder = messages.SensorsEncoder(list(values), names)
    assert encoder.encode(t, values) == messages.encode(
        messages.sensors_message(t, values, names))


@settings(max_examples=150, deadline=None)
@given(_times, _coords, _coords, st.floats(-100.0, 100.0, allow_nan=False),
       st.sampled_from(["map", "odom", 'we%ird"']))
def test_pose_encoder_matches_the_builder(t: float, x: float, y: float, theta: float,
                                          frame_id: str) -> None:
    assert messages.PoseEncoder(frame_id).encode(t, x, y, theta) == messages.encode(
        messages.pose_message(t, x, y, theta, frame_id))


@settings(max_examples=100, deadline=None)
@given(_times, st.binary(max_size=20), st.text(max_size=30))
def test_command_encoder_matches_the_builder(t: float, data: bytes, meaning: str) -> None:
    encoder = messages.CommandEncoder()
    for _ in range(2):  # the second call comes from the cache
        assert encoder.encode(t, data, meaning) == messages.encode(
            messages.command_message(t, data, meaning))


def test_encoders_refuse_what_the_builders_refuse() -> None:
    with pytest.raises(LogWriteError):
        messages.PoseEncoder("map").encode(1.0, math.nan, 0.0, 0.0)
    with pytest.raises(LogWriteError):
        messages.PoseEncoder("map").encode(-1.0, 0.0, 0.0, 0.0)
    with pytest.raises(LogWriteError):
        messages.SensorsEncoder([7], _NAMES).encode(math.inf, {7: 1})
    with pytest.raises(LogWriteError):
        messages.CommandEncoder().encode(-0.5, b"\x80", "Start")
