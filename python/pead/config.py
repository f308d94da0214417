"""Typed task configuration. Defaults come from the Rust presets (the single source of truth);
the Rust side validates every value and names the bad field.

Use ``PeadConfig()`` (the paper's task), ``PeadConfig.preset("hard")``, or
``PeadConfig.from_dict({"physics.friction": 0.5})``. Units are in the field names.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from pead import _native
from pead.errors import ConfigError

_PAPER = _native.preset_config("paper")


def _d(key: str) -> Any:
    value = _PAPER[key]
    if isinstance(value, list):
        return field(default_factory=lambda: list(_PAPER[key]))
    return field(default=value)


@dataclass
class Geometry:
    """Peg group and hole block."""

    peg_positions_mm: list[list[float]] = _d("geometry.peg_positions_mm")
    """Peg (and hole) axis positions (x, y), mm: an asymmetric L, 50 mm in X, 40 mm in Y."""
    peg_side_mm: float = _d("geometry.peg_side_mm")
    """Square peg side, mm (paper 9.9)."""
    peg_length_mm: float = _d("geometry.peg_length_mm")
    """Peg length, mm (paper 30)."""
    hole_side_mm: float = _d("geometry.hole_side_mm")
    """Square hole side, mm (paper 10)."""
    hole_depth_mm: float = _d("geometry.hole_depth_mm")
    """Hole depth, mm (paper 30)."""
    chamfer_mm: float = _d("geometry.chamfer_mm")
    """45° chamfer at each hole rim, mm (paper: none)."""
    block_margin_mm: float = _d("geometry.block_margin_mm")
    """Block material around the outer holes, mm."""
    floor_thickness_mm: float = _d("geometry.floor_thickness_mm")
    """Block floor under the holes, mm."""
    peg_density_kg_m3: float = _d("geometry.peg_density_kg_m3")
    """Peg density, kg/m³ (steel)."""
    holder_mass_kg: float = _d("geometry.holder_mass_kg")
    """Extra mass lumped at the sensor point, kg."""


@dataclass
class Physics:
    """Solver, contacts and the robot + sensor coupling (evidence in docs/physics.md)."""

    dt_s: float = _d("physics.dt_s")
    """Physics step, s."""
    solver_iterations: int = _d("physics.solver_iterations")
    """Rapier solver iterations (substeps) per physics step."""
    pgs_iterations: int = _d("physics.pgs_iterations")
    """PGS iterations per solver iteration (4 converges the coupling)."""
    control_period_s: float = _d("physics.control_period_s")
    """Control period, s (a multiple of dt_s)."""
    friction: float = _d("physics.friction")
    """Coulomb friction coefficient."""
    contact_frequency_hz: float = _d("physics.contact_frequency_hz")
    """Contact spring natural frequency, Hz."""
    contact_damping_ratio: float = _d("physics.contact_damping_ratio")
    """Contact damping ratio."""
    prediction_distance_mm: float = _d("physics.prediction_distance_mm")
    """Contact prediction distance, mm."""
    soft_ccd_mm: float = _d("physics.soft_ccd_mm")
    """Velocity-based contact prediction of the pegs, mm (0: off)."""
    solver_contact_gap_mm: float = _d("physics.solver_contact_gap_mm")
    """Predicted contacts nearer than this always reach the solver, farther ones only if their
    approach closes them within a step, mm (≥ prediction_distance_mm: all)."""
    penetration_bound_um: float = _d("physics.penetration_bound_um")
    """Accuracy bound on peg/block overlap, µm: deeper warns (RuntimeWarning, once per env)."""
    allowed_linear_error_mm: float = _d("physics.allowed_linear_error_mm")
    """Penetration left uncorrected, mm."""
    coupling_linear_stiffness_n_per_m: float = _d("physics.coupling_linear_stiffness_n_per_m")
    """Robot + sensor translational stiffness, N/m."""
    coupling_angular_stiffness_nm_per_rad: float = _d("physics.coupling_angular_stiffness_nm_per_rad")
    """Robot + sensor rotational stiffness, N·m/rad."""
    coupling_damping_ratio: float = _d("physics.coupling_damping_ratio")
    """Coupling damping as a fraction of critical."""
    gravity_m_s2: float = _d("physics.gravity_m_s2")
    """Gravity along −z, m/s²."""


@dataclass
class Init:
    """Initial error distribution and start depth."""

    position_error_mm: float = _d("init.position_error_mm")
    """Uniform position error half-range per axis, mm (paper 0.2)."""
    rotation_error_rad: float = _d("init.rotation_error_rad")
    """Uniform rotation error half-range per axis, rad (paper 0.5°)."""
    initial_depth_mm: float = _d("init.initial_depth_mm")
    """Pre-insertion depth of the peg tips, mm."""
    approach_s: float = _d("init.approach_s")
    """Time the robot takes to reach the erroneous start pose during reset, s."""


@dataclass
class Compliance:
    """Compliance law p_c = K·A·(F − F_ref), K = diag((a + 1)·K̂) (eq. 7, 10, 11)."""

    k_hat: list[float] = _d("compliance.k_hat")
    """K̂: mm/N for x, y, z; rad/(N·m) for rx, ry, rz."""
    direction: list[float] = _d("compliance.direction")
    """Diagonal of A (1 for pead's sensor sign convention)."""
    f_ref: list[float] = _d("compliance.f_ref")
    """Reference wrench, N and N·m."""
    action_lb: float = _d("compliance.action_lb")
    """Lower action bound (paper −0.8)."""
    action_ub: float = _d("compliance.action_ub")
    """Upper action bound (paper 0.8)."""


@dataclass
class Planner:
    """Constant-velocity planner (eq. 6)."""

    target_depth_mm: float = _d("planner.target_depth_mm")
    """Insertion depth L, mm."""
    target_steps: int = _d("planner.target_steps")
    """Planned steps to reach L."""


@dataclass
class Reward:
    """Reward r = −h_z·Δz − h_F‖F‖ − h_M‖M‖ + r_s (eq. 8, 9)."""

    h_z: float = _d("reward.h_z")
    """Weight of the z motion, per mm."""
    h_f: float = _d("reward.h_f")
    """Weight of ‖F‖, per N."""
    h_m: float = _d("reward.h_m")
    """Weight of ‖M‖, per N·m."""
    success_reward: float = _d("reward.success_reward")
    """Sparse reward on success."""
    overload_reward: float = _d("reward.overload_reward")
    """Sparse reward on overload."""


@dataclass
class Episode:
    """Episode limits."""

    max_steps: int = _d("episode.max_steps")
    """Truncation step count."""
    success_tolerance_mm: float = _d("episode.success_tolerance_mm")
    """Success when depth ≥ L − this, mm."""
    force_limit_n: float = _d("episode.force_limit_n")
    """Overload when ‖F‖ exceeds this, N."""
    moment_limit_nm: float = _d("episode.moment_limit_nm")
    """Overload when ‖M‖ exceeds this, N·m."""


_SECTIONS = {
    "geometry": Geometry,
    "physics": Physics,
    "init": Init,
    "compliance": Compliance,
    "planner": Planner,
    "reward": Reward,
    "episode": Episode,
}


@dataclass
class PeadConfig:
    """The whole task: every section with the paper's defaults."""

    geometry: Geometry = field(default_factory=Geometry)
    physics: Physics = field(default_factory=Physics)
    init: Init = field(default_factory=Init)
    compliance: Compliance = field(default_factory=Compliance)
    planner: Planner = field(default_factory=Planner)
    reward: Reward = field(default_factory=Reward)
    episode: Episode = field(default_factory=Episode)

    def to_dict(self) -> dict[str, Any]:
        """Flat {"section.field": value} form, as the native core takes it."""
        out: dict[str, Any] = {}
        for name in _SECTIONS:
            for f in dataclasses.fields(getattr(self, name)):
                out[f"{name}.{f.name}"] = getattr(getattr(self, name), f.name)
        return out

    @classmethod
    def preset(cls, name: str) -> "PeadConfig":
        """A named Rust preset (``"paper"`` or ``"hard"``)."""
        return cls.from_dict(_native.preset_config(name))

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: "PeadConfig | None" = None) -> "PeadConfig":
        """Applies flat ("physics.friction") or nested ({"physics": {...}}) values to ``base``."""
        cfg = dataclasses.replace(base) if base is not None else cls()
        cfg = cls(**{n: dataclasses.replace(getattr(cfg, n)) for n in _SECTIONS})
        for key, value in _flatten(values).items():
            section, _, name = key.partition(".")
            part = getattr(cfg, section, None) if section in _SECTIONS else None
            if part is None or name not in {f.name for f in dataclasses.fields(part)}:
                raise ConfigError(f"invalid config: unknown field `{key}`")
            setattr(part, name, value)
        return cfg


def _flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in values.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out
