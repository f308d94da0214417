"""``pead.learn.noise.Correlated``: white noise draw for draw at ρ 0; at ρ > 0 an AR(1) process
per env and dimension whose marginal stays N(μ, σ²) and whose step-to-step correlation is ρ;
its state maps exactly through PEAD's extension and survives a checkpoint. ``SdeNoise``
(PPO's gSDE matrices): redrawn at episode ends, every n steps and at an extension; off, it
draws nothing from the stream."""

import numpy as np
import pytest

from pead.learn.noise import Correlated, SdeNoise
from pead.learn.stages import StagePlan


def test_rho_zero_draws_exactly_what_white_gaussian_noise_draws():
    mean, std = np.array([0.1, -0.2, 0.0]), np.array([0.2, 0.1, 0.3])
    noise, rng = Correlated(0.0, np.random.default_rng(5)), np.random.default_rng(5)
    for _ in range(3):
        np.testing.assert_array_equal(noise.draw(mean, std, (4, 3)), rng.normal(mean, std, (4, 3)))
    assert noise.state_dict() == {}


def test_correlated_noise_keeps_its_mean_and_sigma_and_has_correlation_rho():
    mean, std = np.array([0.1, -0.2]), np.array([0.3, 0.05])
    noise = Correlated(0.9, np.random.default_rng(0))
    x = np.stack([noise.draw(mean, std, (8, 2)) for _ in range(20_000)])  # steps × envs × dims
    np.testing.assert_allclose(x.mean(axis=(0, 1)), mean, atol=0.05 * std.max())
    np.testing.assert_allclose(x.std(axis=(0, 1)), std, rtol=0.05)
    u = (x - mean) / std
    lag1 = (u[1:] * u[:-1]).mean() / (u**2).mean()
    assert lag1 == pytest.approx(0.9, abs=0.01)
    assert abs((u[:, 0] * u[:, 1]).mean()) < 0.03, "envs are independent"


def test_the_extension_copies_each_reduced_dimension_state_into_its_slots():
    f, ext = StagePlan.parse("pead", "3d,6d", "1").step_mapping(0)
    noise = Correlated(0.9, np.random.default_rng(1))
    noise.draw(0.0, 1.0, (4, 3))
    before = noise.state.copy()
    noise.extend(ext)
    np.testing.assert_array_equal(noise.state, before @ ext)
    assert noise.draw(0.0, np.ones(6), (4, 6)).shape == (4, 6)


def test_a_checkpointed_state_draws_the_same_next_noise():
    a = Correlated(0.8, np.random.default_rng(2))
    for _ in range(5):
        a.draw(0.0, 0.2, (3, 6))
    b = Correlated(0.8, np.random.default_rng(2))
    b.load_state_dict(a.state_dict())
    b.rng.bit_generator.state = a.rng.bit_generator.state
    np.testing.assert_array_equal(b.draw(0.0, 0.2, (3, 6)), a.draw(0.0, 0.2, (3, 6)))


def test_sde_redraws_at_episode_ends_every_n_steps_and_at_an_extension():
    noise = SdeNoise(True, 3, 16, 4, 3, np.random.default_rng(0), None)
    start = noise.theta.copy()
    noise.step(np.array([2]))
    changed = [not np.array_equal(start[i], noise.theta[i]) for i in range(4)]
    assert changed == [False, False, True, False]
    noise.step(np.array([], int))
    before = noise.theta.copy()
    noise.step(np.array([], int))  # the third step: every env
    assert all(not np.array_equal(before[i], noise.theta[i]) for i in range(4))
    noise.redraw(range(4), 6)
    assert noise.theta.shape == (4, 16, 6) and noise.theta.dtype == np.float32


def test_white_noise_draws_nothing_from_the_noise_stream():
    rng = np.random.default_rng(0)
    state = dict(rng.bit_generator.state)
    noise = SdeNoise(False, 0, 64, 4, 3, rng, None)
    noise.step(np.array([0, 1]))
    noise.redraw(range(4), 6)
    assert noise.theta is None and noise.state_dict() is None and rng.bit_generator.state == state
