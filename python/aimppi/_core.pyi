"""Type stubs of the compiled module aimppi._core (docs/python.md)."""
from typing import Any, Optional, Sequence

import numpy as np

__version__: str

def options_from_dict(options: dict) -> dict: ...
def options_to_dict() -> dict: ...
def option_table() -> list[dict]: ...

class Scene:
    def __init__(self, ego: Any, route: Any, *, target_speed: float = 10.0, time: float = 0.0,
                 ego_history: Any = None, agents: Any = None, agent_ids: Any = None,
                 agent_sizes: Any = None, agent_types: Optional[Sequence[Any]] = None,
                 lanes: Optional[Sequence[Any]] = None, lane_widths: Any = None,
                 lane_ids: Any = None, lane_successors: Optional[Sequence[Sequence[int]]] = None,
                 lane_types: Optional[Sequence[Any]] = None,
                 lane_speed_limits: Any = None) -> None: ...
    @property
    def ego(self) -> np.ndarray: ...
    @property
    def agent_count(self) -> int: ...
    @property
    def lane_count(self) -> int: ...
    @property
    def time(self) -> float: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(text: str) -> "Scene": ...

class Plan:
    status: str
    message: str
    outcome: str
    fallback: bool
    degraded: bool
    over_budget: bool
    usable: bool
    controls: np.ndarray           # (T, 2) accel m/s^2, steering rate rad/s
    trajectory: np.ndarray         # (T + 1, 5) x, y, heading, speed, steering
    collision_profile: np.ndarray  # (T,)
    intent_ids: np.ndarray         # (n,) int32
    intent_probs: np.ndarray       # (n, 3) p_yield, p_proceed, p_no_conflict
    intent_ood: np.ndarray         # (n,) uint32 kOod* bits
    cluster_sizes: np.ndarray
    costs: dict
    times: dict
    cycle: int
    min_cost: float
    mean_cost: float
    effective_sample_size: float
    temperature: float
    clusters: int
    ood_agents: int
    recovery_samples: int  # samples drawn around the recovery plan (mppi.recovery_fraction)
    ood_reasons: int
    out_of_distribution: bool
    counted_flops: float
    counted_risk_flops: float

class Planner:
    def __init__(self, options: Optional[dict] = None, **kwargs: Any) -> None: ...
    def plan(self, scene: Scene) -> Plan: ...
    def reset(self) -> str: ...
    @property
    def setup_status(self) -> str: ...
    @property
    def options(self) -> dict: ...
    @property
    def kernel_isa(self) -> str: ...

class sim:
    @staticmethod
    def config(family: str, overrides: str = "") -> str: ...
    @staticmethod
    def normalise(config: str) -> str: ...
    @staticmethod
    def standard_runs(family: str, base_seed: int = 1000, runs: int = 20) -> list[str]: ...
    @staticmethod
    def drawn_runs(config: str, base_seed: int = 3000, runs: int = 100) -> list[str]: ...
    @staticmethod
    def run(config: str, policy: str = "", options: dict = ...) -> tuple[str, bytes]: ...
    @staticmethod
    def generate_dataset(out_dir: str, episodes: int, first_index: int = 0, seed: int = 1,
                         threads: int = 1) -> str: ...

class eval:
    class EvalRun:
        def __init__(self, argv: Sequence[str]) -> None: ...
        tasks: list[dict]
        settings_id: str
        out: str
        keep_logs: bool
        model_path: str
        def pending(self) -> list[int]: ...
        def run(self, index: int) -> str: ...
        def failed_record(self, index: int, error: str) -> str: ...
        def finish(self) -> tuple[str, bool, str]: ...
