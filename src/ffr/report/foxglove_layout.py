"""The Foxglove layout of a run's bag: the 3D markers, the loop's plots and the controller's status.

``python -m ffr.report.foxglove_layout > foxglove/ffr_bench_layout.json`` writes the layout shipped
in the repository (for the chaser's +/-50 N m actuator); ``layout(torque_limit_nm=...)`` gives the
same layout for another actuator. Foxglove's layout format (what "Import layout from file" reads
and "Export layout" writes): ``configById`` (one config per panel id ``Type!name``), the mosaic tree
``layout`` (``first``/``second``/``direction``/``splitPercentage``), ``globalVariables``,
``userNodes`` (user scripts) and ``playbackConfig``.

Panels: a 3D panel on ``/plant/markers`` in the inertial frame; plots of the body rates against the
reference rates, of the attitude errors (the true one, angle of q_R^-1 q, computed by the user
script ``ffr_errors`` from ``/plant/state`` and ``/guidance/reference`` paired by tick; the pseudo
angle errors from ``/controller/status``), of the applied torques with the +/- limit (drawn from
the user script's output) and the saturation flags, of the panel tip deflections; the controller's
mode as state transitions and its last status message.
"""
from __future__ import annotations

import json
import sys
from typing import Any

AXES = ("x", "y", "z")

_SCRIPT = """\
// ffr bench: the true attitude error (rotation angle of q_R^-1 q, shortest rotation) of each tick,
// pairing /plant/state and /guidance/reference by tick, and the actuator limit for the torque plot.
import { Input } from "./types";

export const inputs = ["/plant/state", "/guidance/reference"];
export const output = "/studio_script/ffr_errors";

const TORQUE_LIMIT_NM = @LIMIT@;

type Quat = { x: number; y: number; z: number; w: number };
type Output = {
  tick: number;
  attitude_error_deg: number;
  torque_limit_nm: number;
  minus_torque_limit_nm: number;
};

const states = new Map<number, Quat>();
const references = new Map<number, Quat>();

export default function script(
  event: Input<"/plant/state"> | Input<"/guidance/reference">,
): Output | undefined {
  const message = event.message as any;
  const tick = Number(message.tick);
  if (event.topic === "/guidance/reference") {
    references.set(tick, message.q_rn);
  } else {
    states.set(tick, message.q_bn);
  }
  const q = states.get(tick);
  const r = references.get(tick);
  if (q === undefined || r === undefined) {
    return undefined;
  }
  states.delete(tick);
  references.delete(tick);
  const norm = Math.hypot(q.x, q.y, q.z, q.w) * Math.hypot(r.x, r.y, r.z, r.w);
  const dot = Math.abs(q.x * r.x + q.y * r.y + q.z * r.z + q.w * r.w) / norm;
  return {
    tick,
    attitude_error_deg: (2 * Math.acos(Math.min(1, dot)) * 180) / Math.PI,
    torque_limit_nm: TORQUE_LIMIT_NM,
    minus_torque_limit_nm: -TORQUE_LIMIT_NM,
  };
}
"""

COLOURS = ("#d62728", "#2ca02c", "#1f77b4")


def _path(value: str, label: str, colour: str | None = None) -> dict[str, Any]:
    path = {"value": value, "enabled": True, "timestampMethod": "receiveTime", "label": label}
    if colour:
        path["color"] = colour
    return path


def _plot(title: str, paths: list[dict[str, Any]]) -> dict[str, Any]:
    return {"paths": paths, "foxglovePanelTitle": title, "showXAxisLabels": True, "showYAxisLabels": True,
            "showLegend": True, "legendDisplay": "floating", "showPlotValuesInLegend": False, "isSynced": True,
            "xAxisVal": "timestamp", "sidebarDimension": 240}


def _tree(first: Any, second: Any, direction: str, split: float) -> dict[str, Any]:
    return {"first": first, "second": second, "direction": direction, "splitPercentage": split}


def layout(torque_limit_nm: float = 50.0, panels: int = 2) -> dict[str, Any]:
    """The layout (see the module docstring); ``panels``: how many appendages the tip plot lists."""
    rates = []
    for i, axis in enumerate(AXES):
        rates.append(_path(f"/plant/state.omega_bn_b.{axis}", f"omega_{axis} [rad/s]", COLOURS[i]))
        rates.append(_path(f"/guidance/reference.omega_rn_r.{axis}", f"reference omega_R,{axis} [rad/s]"))
    attitude = [_path("/studio_script/ffr_errors.attitude_error_deg", "true attitude error [deg]", "#000000")]
    attitude += [_path(f"/controller/status.angle_error.{axis}", f"controller angle error {axis} [rad]", COLOURS[i])
                 for i, axis in enumerate(AXES)]
    torques = [_path(f"/plant/applied_torque.vector.{axis}", f"applied M_{axis} [N m]", COLOURS[i])
               for i, axis in enumerate(AXES)]
    torques += [_path("/studio_script/ffr_errors.torque_limit_nm", "+limit [N m]", "#7f7f7f"),
                _path("/studio_script/ffr_errors.minus_torque_limit_nm", "-limit [N m]", "#7f7f7f")]
    saturation = [_path(f"/controller/status.saturated[{i}]", f"saturated {axis}", COLOURS[i])
                  for i, axis in enumerate(AXES)]
    tips = [_path(f"/plant/panels.panels[{p}].tip_deflection_b.{axis}", f"panel {p} {axis} [m]", COLOURS[i])
            for p in range(panels) for i, axis in enumerate(AXES)]
    config = {
        "3D!spacecraft": {
            "foxglovePanelTitle": "Spacecraft (plant/markers, inertial frame)",
            "cameraState": {"perspective": True, "distance": 40.0, "phi": 60.0, "thetaOffset": 45.0,
                            "targetOffset": [0.0, 0.0, 0.0], "target": [0.0, 0.0, 0.0],
                            "targetOrientation": [0.0, 0.0, 0.0, 1.0], "fovy": 45.0, "near": 0.05, "far": 5000.0},
            "followMode": "follow-none",
            "followTf": "inertial",
            "scene": {"enableStats": False, "backgroundColor": "#15181d", "labelScaleFactor": 1.0},
            "transforms": {},
            "topics": {"/plant/markers": {"visible": True}},
            "layers": {"grid": {"visible": True, "frameLocked": True, "label": "Grid", "instanceId": "grid",
                                "layerId": "foxglove.Grid", "frameId": "inertial", "size": 40, "divisions": 20,
                                "lineWidth": 1, "color": "#248eff40", "position": [0, 0, 0],
                                "rotation": [0, 0, 0]}},
            "publish": {"type": "point", "poseTopic": "/move_base_simple/goal", "pointTopic": "/clicked_point",
                        "poseEstimateTopic": "/initialpose"},
        },
        "Plot!rates": _plot("Body rates and references [rad/s]", rates),
        "Plot!attitude": _plot("Attitude errors: true [deg], pseudo angles [rad]", attitude),
        "Plot!torques": _plot(f"Applied torques and the +/-{torque_limit_nm:g} N m limit", torques),
        "Plot!saturation": _plot("Saturated axes (1: clipped)", saturation),
        "Plot!tips": _plot("Panel tip elastic deflection, hub frame [m]", tips),
        "StateTransitions!mode": {"foxglovePanelTitle": "Controller mode and guidance phase", "isSynced": True,
                                  "paths": [{"value": "/controller/status.mode", "timestampMethod": "receiveTime",
                                             "label": "controller mode"},
                                            {"value": "/guidance/reference.phase", "timestampMethod": "receiveTime",
                                             "label": "guidance phase"}]},
        "RawMessages!status": {"foxglovePanelTitle": "Controller status", "topicPath": "/controller/status",
                               "diffEnabled": False, "diffMethod": "custom", "diffTopicPath": "",
                               "showFullMessageForDiff": False},
    }
    plots = _tree("Plot!rates", _tree("Plot!attitude", _tree(_tree("Plot!torques", "Plot!saturation", "column", 70),
                                                               "Plot!tips", "column", 55), "column", 33), "column", 25)
    left = _tree("3D!spacecraft", _tree("StateTransitions!mode", "RawMessages!status", "column", 45), "column", 70)
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {"ffr_errors": {"name": "ffr_errors",
                                     "sourceCode": _SCRIPT.replace("@LIMIT@", repr(float(torque_limit_nm)))}},
        "playbackConfig": {"speed": 1.0},
        "layout": _tree(left, plots, "row", 45),
    }


def main() -> int:
    json.dump(layout(), sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
