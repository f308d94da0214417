"""rollout: one episode per env through the public env, with masks that mark each episode's steps."""

import numpy as np

from pead import PeadConfig
from pead.rollout import episode, physics_digest, rollout



def test_each_env_runs_exactly_one_episode_and_the_masks_mark_its_steps():
    config = PeadConfig.from_dict({"episode.max_steps": 5})
    steps = list(rollout(lambda obs: np.zeros((len(obs), 6)), config, seeds=[1, 2, 3]))
    assert steps[0].step == 0 and not steps[0].live.any() and steps[0].info == {}
    live = np.stack([s.live for s in steps[1:]])
    ended = np.stack([s.ended for s in steps[1:]])
    assert (ended.sum(0) == 1).all(), "one end per env"
    # Live from the first step up to and including its end, never after.
    for i in range(3):
        end = int(np.flatnonzero(ended[:, i])[0])
        assert live[: end + 1, i].all() and not live[end + 1 :, i].any()
        assert steps[end + 1].info["steps"][i] <= 5


def test_an_episode_from_a_fixed_error_is_reproducible_and_carries_poses_and_contacts():
    config = PeadConfig.preset("paper")
    error = np.array([0.2, 0.2, 0.2, *np.radians([0.5] * 3)])
    a = episode(lambda obs: np.zeros((len(obs), 6)), config, error=error, contacts=True)
    b = episode(lambda obs: np.zeros((len(obs), 6)), config, error=error)
    assert len(a) == len(b) > 2 and a[-1].ended[0]
    np.testing.assert_array_equal(np.stack([s.obs for s in a]), np.stack([s.obs for s in b]))
    assert all(s.pose is not None and s.pose.shape == (1, 6) for s in a)
    assert all(s.contacts is not None and set(s.contacts[0]) >= {"point_mm", "impulse_n_s"} for s in a)
    assert b[0].contacts is None


def test_the_physics_digest_is_stable_and_changes_with_the_physics():
    paper = PeadConfig.preset("paper")
    a = physics_digest(paper)
    assert len(a) == 16 and physics_digest(PeadConfig.preset("paper")) == a
    assert physics_digest(PeadConfig.from_dict({"physics.friction": 0.31}, paper)) != a
    assert physics_digest(PeadConfig.preset("hard")) != a
