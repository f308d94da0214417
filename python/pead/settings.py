"""Run settings shared by every trainer, the sweep, evaluation and the CLI: no torch here, so
``pead --help`` and the study layer's bookkeeping import without it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pead.config import PeadConfig
    from pead.training import PlateauRule, StagePlan


#: Fixed observation scale so the 32-unit networks see O(1) inputs: pose mm, z over the 30 mm
#: travel, rotations over 10 mrad, forces over 10 N, moments over 1 N·m.
OBS_SCALE = np.array([1, 1, 30, 0.01, 0.01, 0.01, 10, 10, 10, 1, 1, 1], np.float32)


@dataclass
class TrainConfig:
    """One training run (shared by DDPG and PPO)."""

    mode: str = "pead"
    """"6d", "3d" (the paper's reduced space, eq. 16) or "pead" (3-D, then extended to 6-D)."""
    stages: str = ""
    """Beyond the paper: action spaces trained in turn, e.g. "1d,3d,6d" (overrides mode)."""
    extend_at: str = "150"
    """Episode(s) after which to extend, e.g. "150" or "50,150" (paper: 150 for DDPG, 800 for
    PPO), or "auto" for the plateau rule (plateau_* options)."""
    plateau_window: int = 20
    """auto: episodes in the moving mean of the reward."""
    plateau_patience: int = 30
    """auto: extend once the moving mean has not improved for this many episodes."""
    plateau_tol: float = 0.01
    """auto: an improvement must beat the best moving mean by this fraction of it."""
    episodes: int = 300
    """Episodes to train."""
    num_envs: int = 4
    """Parallel environments (stepped together in Rust)."""
    threads: int = 2
    """Rust worker threads (they step the envs while torch waits)."""
    torch_threads: int = 1
    """torch intra-op threads. One is fastest for these small nets, and unlike torch's default
    (every core) it does not collapse when another process keeps a core busy."""
    seed: int = 0
    """Seed of torch, numpy and the environments."""
    preset: str = "paper"
    """Task preset: "paper" or "hard"."""
    env: str = ""
    """Env config overrides, comma-separated key=value, e.g. "reward.overload_reward=-5"."""
    out: str = ""
    """Run directory (default runs/ALGO-MODE-PRESET-sSEED)."""
    device: str = "cpu"
    """torch device: "cpu", "cuda" or "auto"."""
    checkpoint_every: int = 50
    """Episodes between resumable checkpoints (a killed run loses at most this many)."""

    def run_dir(self, algo: str) -> str:
        """``out``, or the default name of this run."""
        return self.out or f"runs/{algo}-{self.stages.replace(',', '-') or self.mode}-{self.preset}-s{self.seed}"

    def env_config(self) -> PeadConfig:
        """The preset with ``env`` applied (bad keys or values are a ``ConfigError``)."""
        from pead import _toml as tomllib

        from pead.config import PeadConfig
        from pead.errors import ConfigError

        overrides = {}
        for pair in filter(None, (p.strip() for p in self.env.split(","))):
            key, sep, value = pair.partition("=")
            if not sep:
                raise ConfigError(f"invalid config: env override `{pair}` must be key=value")
            try:
                overrides[key.strip()] = tomllib.loads(f"v = {value.strip()}")["v"]
            except tomllib.TOMLDecodeError:
                raise ConfigError(f"invalid config: env override `{pair}`: not a number or boolean") from None
        cfg = PeadConfig.from_dict(overrides, PeadConfig.preset(self.preset))
        from pead import _native

        _native.VecSim(1, 1, "paper", cfg.to_dict()).close()  # validates in Rust, naming the field
        return cfg

    def plan(self) -> tuple[StagePlan, PlateauRule]:
        """The stages and the extension rule (``pead.training``)."""
        from pead.training import PlateauRule, StagePlan

        return StagePlan.parse(self.mode, self.stages, self.extend_at), \
            PlateauRule(self.plateau_window, self.plateau_patience, self.plateau_tol)
