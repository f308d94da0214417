"""Every config key has a range, and no value that validates can make a native call endless:
values just outside a range, and the most extreme values of the type, are ConfigErrors naming
the key, raised at once; a valid but slow config warns; Ctrl-C interrupts a long call."""

import contextlib
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

from pead import AssemblyVecEnv, _native
from pead.errors import ClosedError, ConfigError

SCHEMA = _native.config_schema()
PAPER = _native.preset_config("paper")


def _limits(bound: str) -> tuple[float, bool, float]:
    low, high = bound[1:-1].split(", ")
    return float(low), bound[0] == "(", float(high)


def _with_first(key: str, bad: float):
    value = PAPER[key]
    if isinstance(value, list) and value and isinstance(value[0], list):
        return [[bad, value[0][1]], *value[1:]]
    if isinstance(value, list):
        return [bad, *value[1:]]
    return bad


def _outside(spec: dict) -> list[float]:
    low, open_low, high = _limits(spec["bound"])
    step = lambda x: max(abs(x), 1.0) * 1e-9  # noqa: E731
    if spec["kind"] == "count":
        return [low - 1, high + 1]
    return [low if open_low else low - step(low), high + step(high)]


def test_every_key_has_a_range_and_a_reason():
    for spec in SCHEMA:
        low, _, high = _limits(spec["bound"])
        assert math.isfinite(low) and math.isfinite(high) and low < high, spec
        assert len(spec["why"]) > 10, spec


@pytest.mark.parametrize("spec", SCHEMA, ids=[s["key"] for s in SCHEMA])
def test_a_value_just_outside_the_range_is_a_config_error_naming_the_key(spec):
    for bad in _outside(spec):
        with pytest.raises(ConfigError, match=spec["key"].replace(".", r"\.")):
            _native.validate_config("paper", {spec["key"]: _with_first(spec["key"], bad)})


@pytest.mark.timeout(30)
@pytest.mark.parametrize("spec", SCHEMA, ids=[s["key"] for s in SCHEMA])
def test_the_most_extreme_values_raise_at_once_instead_of_building(spec):
    for bad in (1e300, -1e300, 2**62, -(2**62)):
        t = time.perf_counter()
        with pytest.raises(ConfigError, match=spec["key"].replace(".", r"\.")):
            AssemblyVecEnv(num_envs=1, config={spec["key"]: _with_first(spec["key"], bad)})
        assert time.perf_counter() - t < 1.0, (spec["key"], bad)


def test_iteration_counts_that_once_hung_construction_are_refused_in_under_a_second():
    for key in ("physics.solver_iterations", "physics.pgs_iterations"):
        t = time.perf_counter()
        with pytest.raises(ConfigError, match=r"must be in \[1, 64\]"):
            AssemblyVecEnv(config={key: 1e12})
        assert time.perf_counter() - t < 1.0


def test_valid_values_over_the_work_budget_name_the_fields_that_set_it():
    with pytest.raises(ConfigError, match=r"a control step .*physics\.dt_s"):
        AssemblyVecEnv(config={"physics.dt_s": 1e-5, "physics.solver_iterations": 64,
                               "physics.pgs_iterations": 64})
    with pytest.raises(ConfigError, match=r"init\.approach_s"):
        # A reset takes one control period of its world, so its approach fits in one.
        AssemblyVecEnv(config={"init.approach_s": 10.0})


def test_a_valid_but_slow_config_warns_before_building():
    with pytest.warns(RuntimeWarning, match="solver passes per control step"):
        AssemblyVecEnv(num_envs=1, config={"physics.solver_iterations": 32, "physics.pgs_iterations": 32}).close()


class _Press:
    """When the Ctrl-C was sent and when the interrupted block ended, on the system-wide
    monotonic clock, so the latency does not count the presser's start-up (seconds on a loaded
    VM, where this test once failed without saying whether it was slow or hung)."""

    pressed_s: float | None = None
    ended_s: float | None = None

    @property
    def latency_s(self) -> float:
        assert self.pressed_s is not None and self.ended_s is not None, "no Ctrl-C was sent"
        return self.ended_s - self.pressed_s


@contextlib.contextmanager
def _ctrl_c_after(delay_s: float, tmp_path):
    """A user's Ctrl-C: SIGINT from another process, as a terminal sends it, so the press needs
    nothing of this interpreter. If the block outlives 20 s, every thread's stack is written to
    a file and shown in the failure, so a hang says where it hung."""
    import faulthandler
    import subprocess
    import sys

    stacks = tmp_path / "stacks.txt"
    stacks.parent.mkdir(parents=True, exist_ok=True)
    press = _Press()
    with stacks.open("w") as out:
        faulthandler.dump_traceback_later(20, file=out)
        # The time is printed before the kill, so a block the signal ended always finds it.
        presser = subprocess.Popen([sys.executable, "-c", f"import os, signal, time; time.sleep({delay_s}); "
                                    f"print(time.monotonic(), flush=True); os.kill({os.getpid()}, signal.SIGINT)"],
                                   stdout=subprocess.PIPE, text=True)
        try:
            yield press
        finally:
            press.ended_s = time.monotonic()
            faulthandler.cancel_dump_traceback_later()
            presser.kill()  # a block that ended early must not get a stray SIGINT later
            printed = presser.communicate()[0].strip()
            press.pressed_s = float(printed) if printed else None
            out.flush()
            if stacks.read_text():  # also when the test's timeout ended the block
                pytest.fail("the call was not interrupted within 20 s; stacks then:\n" + stacks.read_text())


@pytest.fixture
def _foreground_sigint():
    """Ctrl-C as in a terminal's foreground job. A suite launched in the background by a
    non-interactive shell (``cmd &``, as a CI check or a nohup run is) inherits SIGINT ignored
    (SIG_IGN), and Python then installs no handler, so the press this test sends would be
    dropped by the kernel and the call would run on: the 60 s hangs once filed here as a bug.
    The handler Python installs at a terminal's start is set for the test and the inherited
    one put back after it."""
    before = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.timeout(60)
@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals reach the main thread")
def test_sigint_interrupts_a_long_native_call_within_two_seconds(tmp_path, _foreground_sigint):
    slow = {"physics.solver_iterations": 64, "physics.pgs_iterations": 64}
    # Far longer than the test: 2000 such worlds take minutes to build.
    with _ctrl_c_after(0.3, tmp_path / "a") as press, pytest.raises(KeyboardInterrupt):
        AssemblyVecEnv(num_envs=2000, threads=1, config=slow)
    assert press.latency_s < 2.0, f"construction interrupted {press.latency_s:.2f} s after Ctrl-C"
    # A step of 128 such envs (8 worlds of 16, ~0.36 s each) takes ~3 s, so the press lands inside
    # the first step's native call, not in the Python between two steps (16 envs, one world,
    # took 0.36 s a step: a press there was answered by Python and left the batch open).
    n = 128
    env = AssemblyVecEnv(num_envs=n, threads=1, config=slow)
    env.reset(seed=0)
    with _ctrl_c_after(0.3, tmp_path / "b") as press, pytest.raises(KeyboardInterrupt):
        for _ in range(10_000):
            env.step(np.zeros((n, 6), np.float32))
    assert press.latency_s < 2.0, f"stepping interrupted {press.latency_s:.2f} s after Ctrl-C"
    # A half-done step leaves the batch inconsistent: it is closed, not silently corrupt.
    with pytest.raises(ClosedError):
        env.step(np.zeros((n, 6), np.float32))
