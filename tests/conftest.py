"""Shared fixtures: small, fast configs for contract tests. Hypothesis runs derandomized
under CI (the `ci` profile, chosen by the CI environment variable), so a failure there
reproduces; locally it explores new examples every run."""

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture
def shipped_profiles(monkeypatch):
    """The profiles pead ships (the tuned ones included), for tests of what ships with it."""
    import pead.agents.registry as registry

    monkeypatch.setattr(registry, "PROFILES_FILE", Path(registry.__file__).with_name("profiles.toml"))


@pytest.fixture(autouse=True)
def _no_tuned_profiles(tmp_path_factory, monkeypatch):
    """Tests pin what they train: a tuned profile committed later must not change the default
    hyperparameters under them (tests of the profiles point the registry at their own file)."""
    import pead.agents.registry as registry

    empty = tmp_path_factory.getbasetemp() / "no_profiles.toml"
    empty.write_text("")
    monkeypatch.setattr(registry, "PROFILES_FILE", empty)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


def random_actions(rng: np.random.Generator, n: int, dim: int = 6) -> np.ndarray:
    return rng.uniform(-0.8, 0.8, (n, dim)).astype(np.float32)


@pytest.fixture(autouse=True)
def _sigint_handler_restored(request):
    """A test that leaves Python's SIGINT handler replaced breaks Ctrl-C for every later test
    (and, if pead did it, for the user's session): the handler after each test is the one before."""
    import signal

    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    assert after is before, f"{request.node.nodeid} left the SIGINT handler {after!r} (was {before!r})"
