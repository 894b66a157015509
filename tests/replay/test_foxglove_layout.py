"""tools/foxglove-layout.json: the structure Foxglove's "Import layout" takes, and naming only
topics, fields and message paths that real logs of `btheta sim` hold.

The structure follows the app's LayoutData (configById, globalVariables, userNodes,
playbackConfig, layout: a mosaic tree of "Type!id" panel ids), the 3D panel's RendererConfig
and the settings its scene extensions read per topic (poses, foxglove.Grid).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from btheta_daemon.daemon import mcap_writer
from btheta_daemon.daemon.log_extras import MAP_FIELD, TOPIC_MAP
from tests.replay.logs import START, Message, Restarted, messages

LAYOUT = Path(__file__).resolve().parents[2] / "tools" / "foxglove-layout.json"
# Panel types of the app's built-in catalogue that the layout may use.
PANEL_TYPES = {"3D", "Plot", "StateTransitions", "RawMessages", "RosOut", "Indicator",
               "Table"}
PANEL_ID = re.compile(r"^(?P<type>[A-Za-z0-9 ]+)!(?P<id>[A-Za-z0-9_-]+)$")
LAYOUT_KEYS = {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"}
RENDERER_KEYS = {"cameraState", "followTf", "followMode", "scene", "publish", "transforms",
                 "topics", "layers", "imageMode"}
CAMERA_KEYS = {"distance", "perspective", "phi", "thetaOffset", "targetOffset", "target",
               "targetOrientation", "fovy", "near", "far"}
FOLLOW_MODES = {"follow-pose", "follow-position", "follow-none"}
POSE_SETTINGS = {"visible", "type", "axisScale", "arrowScale", "color", "showCovariance",
                 "covarianceColor"}
GRID_SETTINGS = {"visible", "frameLocked", "colorMode", "flatColor", "colorField", "gradient",
                 "colorMap", "explicitAlpha", "minValue", "maxValue"}
GRID_COLOR_MODES = {"flat", "gradient", "colormap", "rgba-fields"}
COLOUR = re.compile(r"^#[0-9a-fA-F]{6}([0-9a-fA-F]{2})?$")
# What the 3D panel must show (issue 6): the map, both poses, the paths and the model.
SHOWN = {TOPIC_MAP, "/pose", "/sim/ground_truth", "/btheta/paths", "/btheta/model", "/tf"}
SCHEMAS = {"foxglove.PoseInFrame": POSE_SETTINGS, "foxglove.Grid": GRID_SETTINGS}


def _layout() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(LAYOUT.read_text(encoding="utf-8"))
    return data


def _tree(node: Any) -> Iterator[str]:
    """The panel ids of a mosaic tree, checking each split node's shape on the way."""
    if isinstance(node, str):
        yield node
        return
    assert set(node) <= {"direction", "first", "second", "splitPercentage"}, node
    assert node["direction"] in ("row", "column")
    assert 0 < node.get("splitPercentage", 50) < 100
    yield from _tree(node["first"])
    yield from _tree(node["second"])


def _paths(config: dict[str, Any]) -> list[str]:
    out = [p["value"] for p in config.get("paths", [])]
    if "topicPath" in config:
        out.append(config["topicPath"])
    return out


def _schemas(ms: list[Message]) -> dict[str, str]:
    return {topic: schema for topic, _, _, schema in ms}


def _first(ms: list[Message], topic: str) -> dict[str, Any]:
    return next(obj for t, _, obj, _ in ms if t == topic)


def _resolve(obj: Any, path: str) -> Any:
    """The value a Foxglove message path (`field.field`, modifiers `@x` dropped) names."""
    for part in path.split("."):
        if part.startswith("@"):
            continue
        assert isinstance(obj, dict) and part in obj, f"{part} not in {obj!r:.200}"
        obj = obj[part]
    return obj


def test_the_file_has_the_structure_the_app_imports() -> None:
    layout = _layout()
    assert set(layout) <= LAYOUT_KEYS | {"linkedGlobalVariables"} and set(layout) >= LAYOUT_KEYS
    assert isinstance(layout["globalVariables"], dict) and isinstance(layout["userNodes"], dict)
    assert isinstance(layout["playbackConfig"]["speed"], (int, float))
    panels = list(_tree(layout["layout"]))
    assert sorted(panels) == sorted(layout["configById"])  # each panel once, each configured
    for panel in panels:
        match = PANEL_ID.match(panel)
        assert match is not None and match["type"] in PANEL_TYPES, panel
    assert {"3D", "Plot", "RosOut"} <= {PANEL_ID.match(p)["type"] for p in panels}  # type: ignore[index]


def test_the_3d_panel_config_is_a_renderer_config() -> None:
    config = _layout()["configById"]["3D!btheta-map"]
    assert set(config) <= RENDERER_KEYS
    assert set(config["cameraState"]) <= CAMERA_KEYS
    assert config["followMode"] in FOLLOW_MODES
    for frame in config["transforms"]:
        assert frame.startswith("frame:")
    for layer_id, layer in config["layers"].items():
        assert layer["instanceId"] == layer_id and layer["layerId"] == "foxglove.Grid"
    shown = {topic for topic, settings in config["topics"].items() if settings["visible"]}
    assert shown >= SHOWN
    assert mcap_writer.TOPIC_PATHS in shown


@pytest.mark.parametrize("which", ["plain", "restarted"])
def test_every_topic_and_path_of_the_layout_is_in_a_real_log(
        which: str, recorded_messages: list[Message], restarted: Restarted) -> None:
    # The plain run is SimSession's (`btheta sim`); the restarted one (`--fault kill_at`)
    # also writes /map (daemon/log_extras.py), which SimSession does not write yet.
    ms = recorded_messages if which == "plain" else messages(restarted.restarted)
    schemas = _schemas(ms)
    layout = _layout()
    topics = layout["configById"]["3D!btheta-map"]["topics"]
    expected = set(topics) - ({TOPIC_MAP} if which == "plain" else set())
    if not any(t == "/btheta/actions" and obj["action"] == "follow_path"
               for t, _, obj, _ in ms):
        # /btheta/paths holds the planned FollowPath polylines, and these tiny runs have
        # none: the name must at least be the writer's.
        expected.discard(mcap_writer.TOPIC_PATHS)
    assert expected <= set(schemas), expected - set(schemas)
    for config in layout["configById"].values():
        for path in _paths(config):
            topic, _, rest = path.partition(".")
            assert topic in schemas, path
            if rest:
                _resolve(_first(ms, topic), rest)


def test_topic_settings_fit_the_logged_schemas(restarted: Restarted) -> None:
    ms = messages(restarted.restarted)
    schemas = _schemas(ms)
    for topic, settings in _layout()["configById"]["3D!btheta-map"]["topics"].items():
        schema = schemas.get(topic, "foxglove.SceneUpdate")  # /btheta/paths, see above
        allowed = SCHEMAS.get(schema, {"visible"})
        assert set(settings) <= allowed, (topic, set(settings) - allowed)
        for key in ("color", "flatColor"):
            if key in settings:
                assert COLOUR.match(settings[key]), settings[key]
        if schema == "foxglove.Grid":
            assert settings["colorMode"] in GRID_COLOR_MODES
            assert all(COLOUR.match(c) for c in settings.get("gradient", []))
            fields = {f["name"] for f in _first(ms, topic)["fields"]}
            assert settings["colorField"] in fields, (topic, fields)


def test_the_map_topic_is_the_world_in_the_map_frame(restarted: Restarted) -> None:
    grid = _first(messages(restarted.restarted), TOPIC_MAP)
    world = restarted.session.world
    assert grid["frame_id"] == "map"
    assert grid["column_count"] == world.width_px
    assert [f["name"] for f in grid["fields"]] == [MAP_FIELD]
    assert (grid["pose"]["position"]["x"], grid["pose"]["position"]["y"]) == world.origin
    assert grid["cell_size"]["x"] == world.resolution


def test_a_simulation_log_places_odom_in_the_map(recorded_messages: list[Message]) -> None:
    # /tf: the planner frame ("odom", where /pose lives) sits at the start in the map, so
    # the 3D panel draws /pose and /sim/ground_truth together.
    tf = [obj for topic, _, obj, _ in recorded_messages if topic == "/tf"]
    assert len(tf) == 1
    assert (tf[0]["parent_frame_id"], tf[0]["child_frame_id"]) == ("map", "odom")
    shift = (tf[0]["translation"]["x"], tf[0]["translation"]["y"])
    assert shift == pytest.approx((START.x, START.y))
    pose = next(obj for topic, _, obj, _ in recorded_messages if topic == "/pose")
    truth = next(obj for topic, _, obj, _ in recorded_messages if topic == "/sim/ground_truth")
    p, q = pose["pose"]["position"], truth["pose"]["position"]
    assert (p["x"] + shift[0], p["y"] + shift[1]) == pytest.approx((q["x"], q["y"]), abs=1e-6)
