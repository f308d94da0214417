"""``pead.learn.noise.Correlated``: white noise draw for draw at ρ 0; at ρ > 0 an AR(1) process
per env and dimension whose marginal stays N(μ, σ²) and whose step-to-step correlation is ρ;
its state maps exactly through PEAD's extension and survives a checkpoint."""

import numpy as np
import pytest

from pead.learn.noise import Correlated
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
