"""Gymnasium contracts of AssemblyEnv and AssemblyVecEnv."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import pead
from pead import AssemblyEnv, AssemblyVecEnv, PeadConfig
from pead.errors import ActionError, ConfigError, PeadError, SimulationError

from conftest import random_actions


def test_single_env_passes_gymnasium_check_env_with_warnings_as_errors():
    # Through make, so the checker can re-create the env in other render modes from its spec.
    env = gymnasium.make("pead/ThreePegAssembly-v0", render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=False)
    env.close()


def test_registered_ids_make_both_presets():
    for env_id, friction in (("pead/ThreePegAssembly-v0", 0.3), ("pead/ThreePegAssemblyHard-v0", 0.5)):
        env = gymnasium.make(env_id)
        assert env.unwrapped.config.physics.friction == friction
        env.close()


def test_make_vec_uses_the_native_vector_env():
    env = gymnasium.make_vec("pead/ThreePegAssembly-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, AssemblyVecEnv)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (3, 12)
    env.close()


def test_vector_step_has_gymnasium_shapes_dtypes_and_info_masks(rng):
    env = AssemblyVecEnv(num_envs=4)
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=3)
    assert obs.shape == (4, 12) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    obs, rew, term, trunc, info = env.step(random_actions(rng, 4))
    assert obs.dtype == np.float32 and rew.shape == (4,) and rew.dtype == np.float64
    assert term.dtype == bool and trunc.dtype == bool and term.shape == trunc.shape == (4,)
    for key in pead.envs.INFO_KEYS:
        assert info[key].shape == (4,)
        assert info["_" + key].dtype == bool and info["_" + key].all()
    env.close()


def test_reset_seed_gives_env_i_seed_plus_i():
    vec = AssemblyVecEnv(num_envs=3)
    single = AssemblyEnv()
    obs, _ = vec.reset(seed=10)
    for i in range(3):
        o, _ = single.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], o)
    again, _ = vec.reset(seed=10)
    np.testing.assert_array_equal(obs, again)


def _vector_vs_singles(threads: int):
    n = 3
    vec = AssemblyVecEnv(num_envs=n, threads=threads)
    singles = [AssemblyEnv() for _ in range(n)]
    rng = np.random.default_rng(5)
    vobs, _ = vec.reset(seed=20)
    sobs = [s.reset(seed=20 + i)[0] for i, s in enumerate(singles)]
    live = [True] * n
    steps = 0
    while any(live):
        a = random_actions(rng, n)
        vo, vr, vt, vtr, _ = vec.step(a)
        for i, s in enumerate(singles):
            if not live[i]:
                continue
            o, r, t, tr, _ = s.step(a[i])
            assert np.array_equal(vo[i], o) and vr[i] == r and vt[i] == t and vtr[i] == tr
            live[i] = not (t or tr)
        steps += 1
    assert steps > 5


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_equals_single_envs_bitwise(threads):
    _vector_vs_singles(threads)


def test_next_step_autoreset_returns_reset_obs_after_an_episode_ends():
    env = AssemblyVecEnv(num_envs=2)
    env.reset(seed=0)
    zeros = np.zeros((2, 6), np.float32)
    done = np.zeros(2, bool)
    for _ in range(120):
        obs, rew, term, trunc, info = env.step(zeros)
        # The step right after a terminal one is the reset step: reward 0, z back at −1 mm ± error.
        np.testing.assert_array_equal(info["autoreset"], done)
        assert (rew[done] == 0).all()
        assert (np.abs(obs[done, 2] + 1.0) <= 0.2 + 1e-6).all()
        done = term | trunc
    env.close()


def test_truncation_is_not_termination_and_success_terminates():
    env = AssemblyEnv()
    env.reset(seed=0)
    while True:
        _, _, term, trunc, info = env.step(np.zeros(6, np.float32))
        if term or trunc:
            break
    assert term and not trunc and info["success"]


def test_render_gives_an_rgb_frame():
    env = AssemblyEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 480, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 4


def test_reset_with_errors_starts_from_the_given_corner_deterministically():
    from pead import _native

    err = np.array([[0.2, 0.2, 0.2, *np.radians([0.5] * 3)], [-0.2, -0.2, -0.2, *np.radians([-0.5] * 3)]])
    # paper-edge turns the error about the sensor point, so the commanded sensor pose is the
    # error itself (the cited cell turns it about the tips: tests/physics/initial_error.rs).
    sim = _native.VecSim(2, preset="paper-edge")
    a, b = sim.reset_with_errors(err), sim.reset_with_errors(err)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a[:, :6], err + [0, 0, -1, 0, 0, 0], atol=1e-9)
    err[1, 3] = np.nan
    with pytest.raises(pead.ActionError, match="env 1"):
        sim.reset_with_errors(err)


def test_snapshot_and_restore_continue_a_batch_bit_identically(rng):
    env = AssemblyVecEnv(3, threads=2, action_mapping="paper")
    env.reset(seed=5)
    for _ in range(60):  # crosses episode ends (about 49 steps each)
        env.step(random_actions(rng, 3, 3))
    snap = env.snapshot()
    assert any(s["episodes"] > 0 for s in snap) and all(s["actions"].shape[1] == 6 for s in snap)
    later = [random_actions(rng, 3, 3) for _ in range(40)]
    expected = [env.step(a) for a in later]
    fresh = AssemblyVecEnv(3, threads=1, action_mapping="paper")
    fresh.restore(snap)
    for a, want in zip(later, expected):
        got = fresh.step(a)
        for g, w in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(g, w)


def test_restore_names_a_malformed_snapshot():
    env = AssemblyVecEnv(2)
    env.reset(seed=0)
    snap = env.snapshot()
    with pytest.raises(ActionError, match="expected 2"):
        env.restore(snap[:1])
    with pytest.raises(SimulationError, match="replay diverged"):
        env.restore([{**s, "pending": True} for s in snap])


def test_the_paper_sensor_is_noisy_and_replays_and_the_isotropic_one_is_ideal():
    # A seeded noisy sensor still reads bit-identically on two fresh envs with the same seed.
    def first_obs(preset, seed):
        env = AssemblyEnv(preset=preset)
        obs, _ = env.reset(seed=seed)
        env.close()
        return obs

    assert np.array_equal(first_obs("paper", 3), first_obs("paper", 3))
    assert np.array_equal(first_obs("paper-isotropic", 3), first_obs("paper-isotropic", 3))
    ideal = PeadConfig.preset("paper-isotropic").sensor
    assert ideal.noise_std == [0.0] * 6 and ideal.filter_cutoff_hz == 0 and ideal.delay_steps == 0
    noisy = PeadConfig.preset("paper").sensor
    assert min(noisy.noise_std) > 0 and noisy.filter_cutoff_hz > 0


def test_the_gymnasium_env_shows_its_contacts_after_a_step():
    env = gymnasium.make("pead/ThreePegAssembly-v0").unwrapped
    env.reset(options={"initial_error": [0.15, 0, 0, 0, 0, 0]})
    before = env.contacts()
    env.step(np.zeros(6, np.float32))
    c = env.contacts()
    assert set(c) == {"point_mm", "normal", "dist_mm", "impulse_n_s"} == set(before)
    k = len(c["dist_mm"])
    assert k > 0, "a 0.15 mm offset presses the pegs against the hole walls"
    assert c["point_mm"].shape == c["normal"].shape == (k, 3) and c["impulse_n_s"].shape == (k,)
    env.close()


def test_contact_impulses_balance_the_sensor_against_a_frictionless_wall():
    cfg = PeadConfig.from_dict({"physics.friction": 0.0, "init.approach_s": 0.2, "physics.control_period_s": 0.2}, PeadConfig.preset("paper-isotropic"))
    env = AssemblyVecEnv(num_envs=1, config=cfg)
    obs, _ = env.reset(options={"initial_errors": np.array([[0.15, 0, 0, 0, 0, 0]])})
    c = env.contacts(0)
    assert (c["impulse_n_s"] >= 0).all() and (c["impulse_n_s"] > 0).any()
    force = (c["normal"] * c["impulse_n_s"][:, None] / cfg.physics.dt_s).sum(0)
    sensor = obs[0, 6:9]
    assert sensor[0] < -3, "the wall pushes the pegs back in −x"
    # The tolerance of crates/sim/tests/physics/contact.rs: 1 % or 0.05 N per axis (obs are float32).
    assert np.all(np.abs(force - sensor) <= np.maximum(0.01 * np.abs(force), 0.05)), (force, sensor)
    with pytest.raises(ActionError, match="env index 1"):
        env.contacts(1)
    env.close()


def test_initial_errors_of_the_wrong_shape_are_config_errors():
    env = AssemblyVecEnv(num_envs=2)
    with pytest.raises(ConfigError, match=r"initial_errors must have shape \(2, 6\)"):
        env.reset(options={"initial_errors": np.zeros((1, 6))})
    env.close()


@pytest.mark.parametrize("bad", [[{"seed": 1}], [{"seed": -1, "episodes": 0, "pending": False, "actions": []}],
                                 [{"seed": 1, "episodes": "x", "pending": False, "actions": []}], ["snapshot"]])
def test_a_malformed_snapshot_is_a_pead_error(bad):
    env = AssemblyVecEnv(num_envs=1)
    env.reset(seed=0)
    with pytest.raises(PeadError):
        env.restore(bad)
    env.close()
