"""Reduced-action mode equals the 6-D env fed a_rd · pinv(F)."""

import numpy as np

from pead import AssemblyVecEnv, _native


def _run(env, actions_seq):
    out = [env.reset(seed=9)[0]]
    for a in actions_seq:
        out.append(env.step(a)[0])
    return np.stack(out)


def test_paper_mapping_copies_reduced_actions_into_their_slots():
    f, ext = _native.paper_action_mapping()
    assert f.shape == (6, 3)
    np.testing.assert_array_equal(ext, [[1, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1]])


def test_reduced_action_env_equals_full_env_fed_extended_actions():
    rng = np.random.default_rng(1)
    for mapping in ("paper", rng.normal(size=(6, 2))):
        red = AssemblyVecEnv(num_envs=2, action_mapping=mapping)
        full = AssemblyVecEnv(num_envs=2)
        ext = red.action_mapping[1]
        seq = [rng.uniform(-0.8, 0.8, (2, ext.shape[0])).astype(np.float32) for _ in range(15)]
        assert red.single_action_space.shape == (ext.shape[0],)
        np.testing.assert_array_equal(_run(red, seq), _run(full, [a.astype(np.float64) @ ext for a in seq]))
