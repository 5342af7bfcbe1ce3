"""A 3D scene of the vehicle for Foxglove or Lichtblick: frame transforms and primitives.

World is the model's inertial frame (X downwind, Z up, the tether anchor at the origin), which
is right-handed with Z up as the viewers expect. Transforms: world -> frame (C and the frame
attitude), frame -> rotor_<name> (the hubs, fixed). Entities: four rotor discs (translucent
cylinders of radius R, coloured by braking torque), the arms, and the tether as a line strip
from the catenary through the truth position.
"""

from __future__ import annotations

import json
import math

import numpy as np

from sitl.model import layout
from sitl.model.kinematics import frame_rotation
from sitl.model.packing import hub_positions
from sitl.model.params import VehicleParams
from sitl.model.tether import TetherError, catenary_profile

TRANSFORMS = "foxglove.FrameTransforms"
SCENE = "foxglove.SceneUpdate"


def _schema(name: str, required: list[str]) -> tuple[str, bytes]:
    """A JSON schema stub: the viewers recognise the type by its name."""
    body = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": name,
            "type": "object", "required": required}
    return "jsonschema", json.dumps(body).encode()


SCHEMAS = {TRANSFORMS: _schema(TRANSFORMS, ["transforms"]),
           SCENE: _schema(SCENE, ["deletions", "entities"])}


def _stamp(t_s: float) -> dict:
    sec = int(math.floor(t_s))
    return {"sec": sec, "nsec": int(round((t_s - sec) * 1e9)) % 1_000_000_000}


def _quaternion_from_matrix(m: np.ndarray) -> dict:
    """Unit quaternion (x, y, z, w) of a proper rotation matrix (columns: child axes in parent)."""
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0,
                      m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0,
                      m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0,
                      m[1, 0] - m[0, 1])
    return {"x": x, "y": y, "z": z, "w": w}


def _vec(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


class Scene:
    """Builds the two scene messages from a truth record (the keys of /truth)."""

    def __init__(self, params: VehicleParams):
        self.params = params
        self.hubs = hub_positions(params.airframe.hub_spacing_m, params.airframe.hub_height_m)
        self.radius = params.rotor.tip_radius_m

    def transforms(self, t_s: float, truth: dict) -> dict:
        attitude = [math.radians(truth[k]) for k in ("xi_deg", "beta_deg", "chi_deg")]
        c_f = np.array(frame_rotation(*attitude))  # rows: frame axes in world
        position = (truth["x_c_m"], truth["y_c_m"], truth["z_c_m"])
        stamp = _stamp(t_s)
        items = [{"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": "frame",
                  "translation": _vec(position), "rotation": _quaternion_from_matrix(c_f.T)}]
        for name, hub in zip(layout.ROTOR_NAMES, self.hubs):
            items.append({"timestamp": stamp, "parent_frame_id": "frame",
                          "child_frame_id": f"rotor_{name}", "translation": _vec(hub),
                          "rotation": IDENTITY})
        return {"transforms": items}

    def update(self, t_s: float, truth: dict) -> dict:
        stamp = _stamp(t_s)
        entities = [self._vehicle(stamp, truth)]
        tether = self._tether(stamp, truth)
        if tether is not None:
            entities.append(tether)
        return {"deletions": [], "entities": entities}

    def _vehicle(self, stamp: dict, truth: dict) -> dict:
        discs = []
        for i in range(len(layout.ROTOR_NAMES)):
            braking = min(1.0, abs(truth.get(f"u{i + 1}_nm", 0.0) or 0.0))
            hub = self.hubs[i]
            discs.append({"pose": {"position": _vec(hub), "orientation": IDENTITY},
                          "size": {"x": 2 * self.radius, "y": 2 * self.radius, "z": 0.05},
                          "bottom_scale": 1.0, "top_scale": 1.0,
                          "color": {"r": 0.2 + 0.8 * braking, "g": 0.6 * (1 - braking),
                                    "b": 0.9 * (1 - braking), "a": 0.5}})
        arms = {"type": 2, "pose": {"position": _vec((0, 0, 0)), "orientation": IDENTITY},
                "thickness": 0.15, "scale_invariant": False,
                "points": [_vec(p) for hub in self.hubs for p in ((0, 0, 0), hub)],
                "color": {"r": 0.3, "g": 0.3, "b": 0.3, "a": 1.0}, "colors": [], "indices": []}
        return {"timestamp": stamp, "frame_id": "frame", "id": "vehicle",
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": True, "metadata": [],
                "arrows": [], "cubes": [], "spheres": [], "cylinders": discs, "lines": [arms],
                "triangles": [], "texts": [], "models": []}

    def _tether(self, stamp: dict, truth: dict) -> dict | None:
        t = self.params.tether
        x, y, z = truth["x_c_m"], truth["y_c_m"], truth["z_c_m"]
        l_p = math.hypot(x, y)
        try:
            s, h = catenary_profile(l_p, z, t.length_m, t.linear_density_kg_per_m *
                                    self.params.environment.gravity_m_per_s2,
                                    t.axial_stiffness_n, n_points=40)
        except TetherError:
            return None
        heading = math.atan2(y, x)
        points = [{"x": float(si * math.cos(heading)), "y": float(si * math.sin(heading)),
                   "z": float(hi)} for si, hi in zip(s, h)]
        line = {"type": 0, "pose": {"position": _vec((0, 0, 0)), "orientation": IDENTITY},
                "thickness": 0.5, "scale_invariant": False, "points": points,
                "color": {"r": 0.9, "g": 0.7, "b": 0.1, "a": 1.0}, "colors": [], "indices": []}
        return {"timestamp": stamp, "frame_id": "world", "id": "tether",
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": [],
                "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [line],
                "triangles": [], "texts": [], "models": []}
