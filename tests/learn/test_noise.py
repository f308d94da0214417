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


def test_keep_draws_what_split_draws_until_the_extension():
    a = Correlated(0.0, np.random.default_rng(3), "keep")
    b = Correlated(0.0, np.random.default_rng(3))
    for _ in range(3):
        np.testing.assert_array_equal(a.draw(0.1, 0.2, (4, 3)), b.draw(0.1, 0.2, (4, 3)))


@pytest.mark.parametrize("rho", [0.0, 0.8])
def test_keep_goes_on_with_the_reduced_noise_and_adds_the_same_sigma_outside_the_old_space(rho):
    """For the paper's F: α, β, γ get the 3-D draw copied (covariance σ² between them, where
    "split" gives 0) plus σ² in the two directions outside the old space that keep their mean
    (σ²·(I − 𝟙𝟙ᵀ/3) on the block): variance 5/3 σ², covariance 2/3 σ² between slots."""
    f, ext = StagePlan.parse("pead", "3d,6d", "1").step_mapping(0)
    noise = Correlated(rho, np.random.default_rng(4), "keep")
    noise.draw(0.0, 1.0, (8, 3))
    noise.extend(ext)
    std = 0.3
    x = np.concatenate([noise.draw(0.0, std, (8, 6)) for _ in range(6000)]) / std
    cov = np.cov(x.T)
    rot = cov[3:, 3:]
    np.testing.assert_allclose(np.diag(rot), 5 / 3, rtol=0.06)
    np.testing.assert_allclose(rot[np.triu_indices(3, 1)], 2 / 3, atol=0.06)
    np.testing.assert_allclose(cov[:2, :2], [[1.5, 0.5], [0.5, 1.5]], atol=0.07)
    np.testing.assert_allclose(cov[2, 2], 1.0, rtol=0.06)
    # Along the tied direction (the mean of α, β, γ) the variance is the 3-D noise's, σ²:
    tied = x[:, 3:].mean(axis=1)
    assert tied.var() == pytest.approx(1.0, rel=0.06)
    split = Correlated(rho, np.random.default_rng(4))
    split.draw(0.0, 1.0, (8, 3))
    split.extend(ext)
    y = np.concatenate([split.draw(0.0, 1.0, (8, 6)) for _ in range(6000)])
    assert y[:, 3:].mean(axis=1).var() == pytest.approx(1 / 3, rel=0.06)


def test_keep_after_two_extensions_keeps_every_earlier_space_and_survives_a_checkpoint():
    plan = StagePlan.parse("pead", "1d,3d,6d", "1,2")
    a = Correlated(0.7, np.random.default_rng(6), "keep")
    a.draw(0.0, 1.0, (2, 1))
    for k, dim in enumerate((3, 6)):
        a.extend(plan.step_mapping(k)[1])
        a.draw(0.0, 1.0, (2, dim))
    assert [m.shape for m in a.terms] == [(1, 6), (3, 6), (6, 6)]
    b = Correlated(0.7, np.random.default_rng(6), "keep")
    b.load_state_dict(a.state_dict())
    b.rng.bit_generator.state = a.rng.bit_generator.state
    np.testing.assert_array_equal(b.draw(0.0, 0.2, (2, 6)), a.draw(0.0, 0.2, (2, 6)))


def test_inside_goes_on_with_the_reduced_noise_alone():
    f, ext = StagePlan.parse("pead", "3d,6d", "1").step_mapping(0)
    noise = Correlated(0.0, np.random.default_rng(7), "inside")
    noise.extend(ext)
    x = np.concatenate([noise.draw(0.0, 1.0, (8, 6)) for _ in range(200)])
    np.testing.assert_array_equal(x[:, 3], x[:, 5])  # α = β = γ: nothing outside the old space
    np.testing.assert_array_equal(x[:, 0], x[:, 1])
    assert x[:, 3].std() == pytest.approx(1.0, rel=0.1)
