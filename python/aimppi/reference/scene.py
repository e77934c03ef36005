"""Scenes of the PyTorch reference planner, and the C++ benchmark workloads
re-created from the same recipe as apps/workloads.cpp (W-ref, W-large).

A scene is plain Python/numpy: the ego state (rear axle, like
aimppi::EgoState), its history (oldest first), agent histories at 0.1 s
(oldest first, rows x, y, heading, speed), the lanes (centreline points and
type) and the route (polyline, target speed). World frame, metres, radians.
"""
import copy
import math
from dataclasses import dataclass, field

import numpy as np

LANE_WIDTH = 3.5
LANE_LENGTH = 400.0


@dataclass
class VehicleParams:  # include/aimppi/dynamics.hpp defaults
    wheelbase: float = 2.9
    length: float = 4.8
    width: float = 2.0
    rear_overhang: float = 1.0
    max_steering: float = 0.6
    max_steering_rate: float = 0.7
    max_accel: float = 3.0
    max_decel: float = 6.0
    max_speed: float = 30.0

    def center_offset(self):
        return 0.5 * self.length - self.rear_overhang


@dataclass
class Scene:
    ego: np.ndarray                      # [5] x, y, heading, speed, steering (rear axle)
    ego_history: list = field(default_factory=list)   # of [5] arrays, oldest first
    agents: list = field(default_factory=list)        # of [H, 4] arrays x, y, heading, speed
    agent_ids: list = field(default_factory=list)
    lanes: list = field(default_factory=list)         # of (points [P, 2], type)
    route: np.ndarray = None                          # [R, 2]
    target_speed: float = 10.0


def step_bicycle(p, s, u, dt):
    """aimppi::step_bicycle in double: returns (next state [5], effective control [2])."""
    x, y, h, v, d = [float(z) for z in s]
    a = min(max(float(u[0]), -p.max_decel), p.max_accel)
    r = min(max(float(u[1]), -p.max_steering_rate), p.max_steering_rate)
    nv = min(max(v + a * dt, 0.0), p.max_speed)
    nd = min(max(d + r * dt, -p.max_steering), p.max_steering)
    out = np.array([x + v * math.cos(h) * dt, y + v * math.sin(h) * dt,
                    h + v * math.tan(d) / p.wheelbase * dt, nv, nd])
    return out, np.array([(nv - v) / dt, (nd - d) / dt])


WORKLOADS = {
    # name: (samples, clusters, rollouts, max_agents, max_map_segments, lanes, agents)
    "W-ref": (1024, 8, 16, 8, 200, 5, 8),
    "W-large": (2048, 16, 32, 16, 400, 10, 16),
}


def make_workload(name):
    """(option overrides, Scene) of apps/workloads.cpp's `name` (W-ref, W-large)."""
    if name not in WORKLOADS:
        raise ValueError("unknown workload %r (known: %s)" % (name, ", ".join(WORKLOADS)))
    samples, clusters, rollouts, max_agents, max_seg, lanes, agents = WORKLOADS[name]
    opts = {"samples": samples, "clusters": clusters, "rollouts": rollouts,
            "max_agents": max_agents, "max_map_segments": max_seg, "map_radius": 100.0}
    ego_lane = lanes // 2
    xs = np.arange(-LANE_LENGTH / 2, LANE_LENGTH / 2 + 1e-9, 10.0)
    lane_list = [(np.stack([xs, np.full_like(xs, (l - ego_lane) * LANE_WIDTH)], 1), 0)
                 for l in range(lanes)]
    rx = np.arange(-50.0, LANE_LENGTH / 2 + 1e-9, 5.0)
    route = np.stack([rx, np.zeros_like(rx)], 1)
    tracks, ids = [], []
    for a in range(agents):
        lane = (a + 1) % lanes if a % lanes == ego_lane else a % lanes
        y = (lane - ego_lane) * LANE_WIDTH
        x = -32.0 + 8.0 * ((a * 5) % 9)
        v = 6.0 + 0.4 * (a % 5)
        tracks.append(np.array([[x - v * 0.1 * (19 - h), y, 0.0, v] for h in range(20)]))
        ids.append(100 + a)
    scene = Scene(ego=np.array([0.0, 0.0, 0.0, 7.0, 0.0]), agents=tracks, agent_ids=ids,
                  lanes=lane_list, route=route, target_speed=8.0)
    return opts, scene


def advance_workload(scene, u, vehicle=None):
    """apps/workloads.cpp advance_workload: the ego by u, agents at constant speed."""
    vehicle = vehicle or VehicleParams()
    scene.ego_history.append(scene.ego.copy())
    if len(scene.ego_history) > 10:
        scene.ego_history.pop(0)
    scene.ego, _ = step_bicycle(vehicle, scene.ego, u, 0.1)
    for i, t in enumerate(scene.agents):
        p = t[-1].copy()
        p[0] += p[3] * 0.1
        scene.agents[i] = np.concatenate([t[1:], p[None]], 0)


def closed_loop_reset(scene, name):
    """The C++ bench starts the workload again when the ego passes x = 150 m."""
    if scene.ego[0] > 150.0:
        return make_workload(name)[1]
    return scene


def straight_scene(speed=7.0, target_speed=8.0, agents=()):
    """A small test scene: one lane along x, the route on it, optional agents
    given as (x, y, speed) with 2 s of constant-speed history."""
    xs = np.arange(-100.0, 200.0 + 1e-9, 10.0)
    lanes = [(np.stack([xs, np.zeros_like(xs)], 1), 0),
             (np.stack([xs, np.full_like(xs, LANE_WIDTH)], 1), 0)]
    tracks = [np.array([[x - v * 0.1 * (19 - h), y, 0.0, v] for h in range(20)])
              for (x, y, v) in agents]
    return Scene(ego=np.array([0.0, 0.0, 0.0, speed, 0.0]), agents=tracks,
                 agent_ids=list(range(100, 100 + len(tracks))), lanes=lanes,
                 route=np.stack([xs, np.zeros_like(xs)], 1), target_speed=target_speed)


def clone(scene):
    return copy.deepcopy(scene)
