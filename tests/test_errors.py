"""Bad input raises pead's documented exceptions, never a PanicException or garbage."""

import numpy as np
import pytest

import pead
from pead import AssemblyEnv, AssemblyVecEnv, PeadConfig
from pead.errors import ActionError, ClosedError, ConfigError, PeadError, ResetNeeded


def test_exception_tree():
    for e in (ActionError, ClosedError, ConfigError, ResetNeeded, pead.SimulationError):
        assert issubclass(e, PeadError)


def test_nan_action_names_the_env_index():
    env = AssemblyVecEnv(num_envs=3)
    env.reset(seed=0)
    a = np.zeros((3, 6), np.float32)
    a[2, 4] = np.nan
    with pytest.raises(ActionError, match=r"env 2.*action\[4\]"):
        env.step(a)
    a[2, 4] = np.inf
    with pytest.raises(ActionError, match="env 2"):
        env.step(a)


@pytest.mark.parametrize("bad", [np.zeros((2, 6)), np.zeros((3, 5)), np.zeros(6), np.zeros((3, 6), np.int64)])
def test_wrong_shape_or_dtype_is_rejected(bad):
    env = AssemblyVecEnv(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(bad)


def test_single_env_rejects_wrong_shape_and_steps_after_the_end():
    env = AssemblyEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.zeros(3, np.float32))
    while True:
        _, _, t, tr, _ = env.step(np.zeros(6, np.float32))
        if t or tr:
            break
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(6, np.float32))


def test_out_of_range_finite_actions_are_clipped_to_the_bounds():
    a, b = AssemblyEnv(), AssemblyEnv()
    a.reset(seed=4)
    b.reset(seed=4)
    oa = a.step(np.full(6, 5.0, np.float32))
    ob = b.step(np.full(6, 0.8, np.float32))
    np.testing.assert_array_equal(oa[0], ob[0])


def test_stepping_a_closed_env_raises():
    env = AssemblyVecEnv(num_envs=1)
    env.reset(seed=0)
    env.close()
    with pytest.raises(ClosedError):
        env.step(np.zeros((1, 6), np.float32))


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"physics.friction": float("nan")}, "physics.friction"),
        ({"physics.coupling_linear_stiffness_n_per_m": -1.0}, "coupling_linear_stiffness_n_per_m"),
        ({"compliance.action_lb": 0.9}, "action_lb"),
        ({"geometry.peg_positions_mm": []}, "peg_positions_mm"),
        ({"physics.frcition": 0.2}, "physics.frcition"),
        ({"compliance.k_hat": [1.0, 2.0]}, "k_hat"),
    ],
)
def test_invalid_config_names_the_field(overrides, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.").replace("[", r"\[")):
        AssemblyVecEnv(num_envs=1, config=overrides)


def test_unknown_preset_and_mapping_are_config_errors():
    with pytest.raises(ConfigError, match="preset"):
        PeadConfig.preset("nope")
    with pytest.raises(ConfigError, match="rank"):
        AssemblyEnv(action_mapping=np.ones((6, 2)))
