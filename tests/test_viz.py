"""The Fig. 7 plot draws a real episode to a file."""

import numpy as np

from pead import AssemblyEnv
from pead.viz import plot_episode


def test_plot_episode_writes_a_png(tmp_path):
    env = AssemblyEnv()
    obs = [env.reset(seed=0)[0]]
    for _ in range(10):
        obs.append(env.step(np.zeros(6, np.float32))[0])
    path = tmp_path / "episode.png"
    axes = plot_episode(np.stack(obs), path=str(path), title="fixed K̂")
    assert path.stat().st_size > 10_000
    assert len(axes[0, 0].lines) == 3
