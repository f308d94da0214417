"""The run directory being written: TensorBoard tags, resume refuses changed settings, the device."""

import pytest
import torch

from pead.agents.ddpg import train
from pead.errors import ConfigError
from pead.learn.run import resolve_device

from tiny_runs import FAST, tiny


@pytest.mark.slow
def test_tensorboard_events_hold_charts_and_losses(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    train(tiny(tmp_path), FAST)
    acc = EventAccumulator(str(tmp_path))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"charts/reward", "charts/success", "charts/peak_force_n", "charts/steps_per_s",
            "losses/qf_loss", "losses/actor_loss"} <= tags
    assert [e.step for e in acc.Scalars("charts/reward")] == list(range(1, 7))


def test_resume_refuses_changed_settings(tmp_path):
    train(tiny(tmp_path), FAST)
    with pytest.raises(ConfigError, match="train.seed 0 → 1"):
        train(tiny(tmp_path, seed=1), FAST, resume=True)
    # A run continues only on the physics it started on.
    config = next(tmp_path.rglob("config.json"))
    config.write_text(config.read_text().replace('"physics": "', '"physics": "0'))
    with pytest.raises(ConfigError, match="physics"):
        train(tiny(tmp_path), FAST, resume=True)


def test_device_cuda_without_a_gpu_is_a_clear_error():
    if torch.cuda.is_available():
        assert resolve_device("cuda") == "cuda"
    else:
        with pytest.raises(ConfigError, match="cuda"):
            resolve_device("cuda")
    assert resolve_device("auto") in ("cpu", "cuda")
