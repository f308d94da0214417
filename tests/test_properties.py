"""Property-based tests of the Python API: whatever the dtype, shape, values, config, seed or
call order, the outcome is a valid result or a ``pead.errors`` exception: never a panic, never
a foreign exception, never a NaN in an observation."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import pead
from pead import AssemblyVecEnv
from pead.errors import PeadError

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
N = 2

floats = st.sampled_from([np.float32, np.float64])
others = st.sampled_from([np.float16, np.int32, np.int64, np.bool_, np.complex64])
shapes = st.sampled_from([(N, 6), (N, 5), (N + 1, 6), (6,), (N, 6, 1), ()])
# 32-bit and normal, so every value is exactly the element of a float32 or float64 array: a
# wider one is an InvalidArgument, and a subnormal flushed to zero (a library in the process may
# set flush-to-zero) is one too, both of the strategy, not of pead.
values = (st.floats(allow_nan=True, allow_infinity=True, width=32, allow_subnormal=False)
          | st.floats(-1.0, 1.0, width=32, allow_subnormal=False))


def valid_obs(obs: np.ndarray) -> None:
    assert obs.shape[-1] == 12 and np.isfinite(obs).all(), obs


@pytest.fixture(scope="module")
def env():
    e = AssemblyVecEnv(num_envs=N, threads=1)
    e.reset(seed=0)
    yield e
    e.close()


@FAST
@given(actions=hnp.arrays(floats, shapes, elements=values) | hnp.arrays(others, shapes)
       | st.lists(st.floats(), max_size=8) | st.none())
def test_any_action_gives_a_finite_step_or_a_pead_error(env, actions):
    try:
        obs, reward, term, trunc, info = env.step(actions)
    except PeadError:
        return
    valid_obs(obs)
    assert np.isfinite(reward).all()


config_values = (st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(2**70), 2**70)
                 | st.lists(st.floats(-10, 10), max_size=8) | st.booleans() | st.text(max_size=3) | st.none())


@FAST
@given(overrides=st.dictionaries(st.sampled_from(pead._native.config_keys() + ["physics.nope", "x"]),
                                 config_values, max_size=3))
def test_any_config_builds_an_env_or_raises_a_config_error(overrides):
    # Construction only: a valid but extreme config (dt 1e-9 s) may legitimately take ages to step.
    try:
        AssemblyVecEnv(num_envs=1, config=overrides).close()
    except PeadError:
        pass


@FAST
@given(seed=st.integers(-(2**70), 2**70) | st.floats() | st.lists(st.integers(-5, 2**65), min_size=0, max_size=4)
       | st.text(max_size=2) | st.booleans())
def test_any_seed_resets_or_raises_a_pead_error(env, seed):
    try:
        obs, _ = env.reset(seed=seed)
    except PeadError:
        return
    valid_obs(obs)


ops = st.lists(st.sampled_from(["reset", "step", "step_bad", "snapshot", "restore", "close", "render"]),
               min_size=1, max_size=8)


@FAST
@given(calls=ops)
def test_any_call_order_gives_valid_results_or_pead_errors(calls):
    env = AssemblyVecEnv(num_envs=N, threads=1)
    snap = None
    for call in calls:
        try:
            if call == "reset":
                valid_obs(env.reset(seed=1)[0])
            elif call == "step":
                valid_obs(env.step(np.zeros((N, 6), np.float32))[0])
            elif call == "step_bad":
                env.step(np.full((N, 6), np.nan, np.float32))
            elif call == "snapshot":
                snap = env.snapshot()
            elif call == "restore" and snap is not None:
                valid_obs(env.restore(snap))
            elif call == "close":
                env.close()
            elif call == "render":
                env.render()
        except PeadError:
            pass
