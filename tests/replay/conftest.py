"""One real recorded run shared by the replay tests (recording it takes a few seconds)."""

from __future__ import annotations

import pytest

from btheta_daemon.replay.replayed import Replayed, replay_log
from tests.replay.logs import (
    Message,
    Recorded,
    Restarted,
    messages,
    record_restarted_run,
    record_run,
)

# Simulated seconds: well into the run on the tiny map, past several planner steps.
KILL_AT = 8.0


@pytest.fixture(scope="session")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    return record_run(tmp_path_factory.mktemp("recorded"))


@pytest.fixture(scope="session")
def recorded_messages(recorded: Recorded) -> list[Message]:
    """The recorded log's messages in file order (read once)."""
    return messages(recorded.log)


@pytest.fixture(scope="session")
def whole(recorded: Recorded) -> Replayed:
    """The recorded run replayed whole (map found next to the log)."""
    return replay_log(recorded.log)


@pytest.fixture(scope="session")
def restarted(tmp_path_factory: pytest.TempPathFactory) -> Restarted:
    """A run killed at KILL_AT and restarted from its checkpoint (`--fault kill_at`)."""
    return record_restarted_run(tmp_path_factory.mktemp("restarted"), KILL_AT)
