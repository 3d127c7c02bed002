"""The shipped Foxglove layout is the generated one, its mosaic names exactly its panels, and every
plotted message path exists in the bench's message definitions (a typo would plot nothing)."""
from __future__ import annotations

import json
import re
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

from ffr.report.foxglove_layout import layout
from ffr_ros.topics import TOPIC_TYPES

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "foxglove" / "ffr_bench_layout.json"
SCRIPT_FIELDS = {"tick", "attitude_error_deg", "torque_limit_nm", "minus_torque_limit_nm"}


def typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    for path in sorted((ROOT / "msgs" / "msg").glob("*.msg")):
        store.register(get_types_from_msg(path.read_text(), f"ffr_msgs/msg/{path.stem}"))
    return store


def resolve(store, msgtype: str, fields: list[str]) -> bool:
    """Whether the field path (names, with [i] indexing of arrays) exists in msgtype."""
    for field in fields:
        name, index = re.fullmatch(r"([a-z_0-9]+)(\[\d+\])?", field).groups()
        defs = dict(store.fielddefs[msgtype][1])
        if name not in defs:
            return False
        kind, detail = defs[name]
        if index:
            if kind not in (Nodetype.ARRAY, Nodetype.SEQUENCE):
                return False
            kind, detail = detail[0]
        if kind == Nodetype.NAME:
            msgtype = detail
        elif kind != Nodetype.BASE:
            return False
    return True


def panel_ids(tree) -> set[str]:
    if isinstance(tree, str):
        return {tree}
    return panel_ids(tree["first"]) | panel_ids(tree["second"])


def test_shipped_layout_is_the_generated_one():
    assert json.loads(SHIPPED.read_text()) == layout(), \
        "regenerate with: .venv/bin/python -m ffr.report.foxglove_layout > foxglove/ffr_bench_layout.json"


def test_layout_panels_and_paths_exist():
    data = layout()
    assert panel_ids(data["layout"]) == set(data["configById"])
    store = typestore()
    types = {"/" + topic.lstrip("/"): msgtype for topic, msgtype in TOPIC_TYPES.items()}
    checked = 0
    for panel, config in data["configById"].items():
        for path in config.get("paths", []):
            topic, _, rest = path["value"].partition(".")
            if topic == "/studio_script/ffr_errors":
                assert rest in SCRIPT_FIELDS, path
            else:
                assert topic in types, (panel, path["value"])
                assert resolve(store, types[topic], rest.split(".")), (panel, path["value"])
            checked += 1
    assert checked >= 20
    assert "/plant/markers" in data["configById"]["3D!spacecraft"]["topics"]
    # the user script reads the topics it pairs and emits the fields the plots use
    script = data["userNodes"]["ffr_errors"]["sourceCode"]
    assert 'inputs = ["/plant/state", "/guidance/reference"]' in script
    assert all(field in script for field in SCRIPT_FIELDS)
    # negative control: a misspelt field is caught
    assert not resolve(store, "ffr_msgs/msg/PlantState", ["omega_bn_b", "w"])
