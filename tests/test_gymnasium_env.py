"""The Gymnasium adapter passes Gymnasium's own environment checker."""

import pytest

gym = pytest.importorskip("gymnasium", exc_type=ImportError)


def test_env_checker_and_determinism():
    import polhom_logic.gymnasium_env  # noqa: F401  (registers the id)
    from gymnasium.utils.env_checker import check_env

    from polhom_logic.domain import ReachDoor

    env = gym.make("polhom_logic/GridWorld-v0", world="e1_four_rooms", task=ReachDoor(goal=2), stochastic=True)
    check_env(env.unwrapped, skip_render_check=True)

    def rollout(seed):
        obs, _ = env.reset(seed=seed)
        seq = [obs]
        for t in range(100):
            obs, r, term, trunc, _ = env.step(t % 3)
            seq.append((obs, r))
            if term or trunc:
                obs, _ = env.reset()
        return seq
    assert rollout(3) == rollout(3)
    assert env.unwrapped.P[0][0][0][0] > 0
