"""Smoke test of an installed pead (run by scripts/check_pythons.sh in a fresh venv).

gymnasium make / make_vec and a few steps, the import of every module, and ``pead --help``.
Without torch, only the training and algorithm modules may fail to import, and only for torch;
the study layer's statistics libraries (scipy, rliable) are left out of these venvs like torch,
and only ``pead.study`` modules may need them.
"""

import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import gymnasium
import numpy as np

import pead

#: Modules that need torch (the torch parts of the training layer, the algorithms and the
#: study layer above them); everything else must not.
NEEDS_TORCH = ("pead.agents", "pead.study", "pead.learn.run", "pead.learn.checkpoint", "pead.learn.extend",
               "pead.learn.noise", "pead.learn.offpolicy", "pead.learn.twinq")
#: The study layer's statistics libraries (``pead.study.stats``): heavy, and not installed here.
STATS_LIBS = ("scipy", "rliable")

env = gymnasium.make("pead/ThreePegAssembly-v0")
obs, _ = env.reset(seed=0)
for _ in range(3):
    obs, reward, term, trunc, info = env.step(np.zeros(6, np.float32))
assert obs.shape == (12,) and np.isfinite(obs).all() and np.isfinite(reward), (obs, reward)
envs = gymnasium.make_vec("pead/ThreePegAssembly-v0", num_envs=3, vectorization_mode="vector_entry_point", threads=2)
obs, _ = envs.reset(seed=0)
for _ in range(3):
    obs, reward, term, trunc, info = envs.step(envs.action_space.sample())
assert obs.shape == (3, 12) and np.isfinite(obs).all(), obs
envs.close()

try:
    import torch  # noqa: F401

    has_torch = True
except ModuleNotFoundError:
    has_torch = False
names = ["pead"] + [m.name for m in pkgutil.walk_packages(pead.__path__, "pead.")]
skipped = []
for name in names:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as e:
        missing = (e.name or "").split(".")[0]
        torch_ok = not has_torch and missing == "torch" and name.startswith(NEEDS_TORCH)
        stats_ok = missing in STATS_LIBS and name.startswith("pead.study")
        if not (torch_ok or stats_ok):
            raise
        skipped.append(name)
from pead import _toml  # noqa: E402  (tomllib, or tomli on 3.10: what sweep specs are read with)

assert _toml.loads("episodes = 300")["episodes"] == 300
cli = Path(sys.executable).with_name("pead")
help_text = subprocess.run([str(cli), "--help"], capture_output=True, text=True, check=True).stdout
assert "train" in help_text and "reproduce" in help_text, help_text
keys = subprocess.run([str(cli), "config"], capture_output=True, text=True, check=True).stdout
assert "physics.friction" in keys, keys
print(f"smoke ok on Python {sys.version.split()[0]}: {len(names) - len(skipped)} modules imported"
      + (f", {len(skipped)} need torch or the statistics libraries (not installed)" if skipped else ""))
