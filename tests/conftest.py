"""Shared fixtures: small, fast configs for contract tests."""

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


def random_actions(rng: np.random.Generator, n: int, dim: int = 6) -> np.ndarray:
    return rng.uniform(-0.8, 0.8, (n, dim)).astype(np.float32)
