"""Does a trained policy's score depend on the contact model's softness? Scores each run
directory's policy and fixed K̂ on the run's own held-out episodes twice: on its preset, and on
the same preset with contact springs twice as stiff (8 kHz) and twice the solver iterations, so
that the same force penetrates about a quarter as deep.

    .venv/bin/python scripts/stiff_contact_check.py runs/ars-decay/runs/ars-3d-6d-xauto-hard-s5-cc996e [more]
"""

from __future__ import annotations

import sys
import warnings

from pead.config import PeadConfig, parse_overrides
from pead.learn.rundir import RunDir
from pead.study.evaluation import fixed_k_hat, load_policy, run_episodes

STIFF = "physics.contact_frequency_hz=8000,physics.solver_iterations=10"


def main(run_dirs: list[str], episodes: int = 20) -> None:
    warnings.simplefilter("ignore", RuntimeWarning)  # the penetration warnings this check is about
    for rd in run_dirs:
        run = RunDir(rd)
        preset, seed = run.settings().train.preset, run.summary().eval["seed"]
        base = PeadConfig.preset(preset)
        stiff = PeadConfig.from_dict(parse_overrides(STIFF), base=base).validate()
        policy = load_policy(rd)
        for label, config in (("preset", base), ("stiff contact", stiff)):
            t = run_episodes(policy, preset, episodes, seed, threads=1, config=config)
            f = run_episodes(fixed_k_hat, preset, episodes, seed, threads=1, config=config)
            print(f"{rd}: {preset}, {label}: trained {t['reward']:.2f} ({t['success']:.0%}), "
                  f"fixed K̂ {f['reward']:.2f} ({f['success']:.0%})", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
