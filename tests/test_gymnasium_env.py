"""The Gymnasium adapter passes Gymnasium's own environment checker."""

import pytest

gym = pytest.importorskip("gymnasium", exc_type=ImportError)


def test_env_checker_and_determinism():
    import polhom_logic.envs.gymnasium_env  # noqa: F401  (registers the id)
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
    # issue 31: P was only checked to have one positive probability; it is the world's model, outcome by outcome
    from polhom_logic.domain import GridWorld
    P = env.unwrapped.P
    w = GridWorld("e1_four_rooms", ReachDoor(goal=2), stochastic=True)
    assert len(P) == w.n_states
    for s in range(w.n_states):
        for a in range(w.n_actions):
            live = w.prob[s, a] > 0
            expected = sorted(zip(w.prob[s, a][live].tolist(), w.next_state[s, a][live].tolist(),
                                  w.reward[s, a][live].tolist(), w.done[s, a][live].tolist()))
            assert sorted(P[s][a]) == expected, (s, a)


@pytest.mark.parametrize("observation", ["dict", "id"])
@pytest.mark.parametrize("codes", ["polhom", "minigrid"])
def test_env_checker_passes_without_a_warning(observation, codes):
    import warnings

    from gymnasium.utils.env_checker import check_env

    import polhom_logic.envs.gymnasium_env  # noqa: F401
    from polhom_logic.domain import CleanRooms, parse_map

    tiny = parse_map("floor 0:\n#######\n#b.#..#\n#..D.T#\n#r.#..#\n#######\n", name="tiny")   # two objects, a trash can
    env = gym.make("polhom_logic/GridWorld-v0", world=tiny, task=CleanRooms(), stochastic=True,
                   render_mode="rgb_array", observation=observation, action_codes=codes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)            # the render check included, every render mode


def test_registered_time_limit_and_seeding():
    import polhom_logic.envs.gymnasium_env  # noqa: F401
    env = gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms", stochastic=True)
    assert env.spec.max_episode_steps == 1000
    obs, _ = env.reset(seed=5)
    steps = 0
    truncated = terminated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, _ = env.step(1)         # turning forever never arrives
        steps += 1
    assert truncated and steps == 1000
    a = [env.reset(seed=9)[0]["state"] for _ in range(1)] + [env.step(0)[0]["state"] for _ in range(20)]
    b = [env.reset(seed=9)[0]["state"] for _ in range(1)] + [env.step(0)[0]["state"] for _ in range(20)]
    assert a == b                                             # every draw from the env's np_random


def test_minigrid_action_codes_and_observation():
    from polhom_logic.domain import CleanRooms, ReachDoor
    from polhom_logic.envs.gymnasium_env import MINIGRID_ACTIONS, GridWorldEnv

    env = GridWorldEnv("e1_two_rooms", ReachDoor(goal=0), action_codes="minigrid")
    assert env.action_space.n == 7 and set(MINIGRID_ACTIONS) == set(range(7))
    obs, _ = env.reset(seed=0, options={"state": (6, 5, 0)})
    assert (obs["x"], obs["y"], obs["o"], obs["floor"]) == (6, 5, 0, 0)
    assert env.step(0)[0]["o"] == 3         # left: from +x to -y, MiniGrid's orientation codes
    assert env.step(1)[0]["o"] == 0         # right
    assert env.step(2)[0]["x"] == 7         # forward
    obs, r, term, trunc, info = env.step(5)  # toggle: no such action here
    assert info["no_op"] and r == -0.25 and obs["x"] == 7
    clean = GridWorldEnv("e3_clean_rooms", CleanRooms(), action_codes="minigrid")
    assert clean._code[3] == clean._code[4] == clean.world.action_names.index("PICK-DROP")
    with pytest.raises(Exception, match=r"action: expected an int 0..6 \(MiniGrid.s codes\), got 9"):
        env.step(9)
    with pytest.raises(Exception, match=r"observation: expected 'dict' or 'id', got 'pixels'"):
        GridWorldEnv(observation="pixels")


def test_rgb_array_draws_the_agent_where_it_is():
    import numpy as np

    from polhom_logic.domain import ReachDoor
    from polhom_logic.envs.gymnasium_env import GridWorldEnv

    env = GridWorldEnv("e1_two_rooms", ReachDoor(goal=0), render_mode="rgb_array")
    env.reset(seed=0, options={"state": (6, 5, 0)})
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    h, w = env.world.grid.height, env.world.grid.width
    cy, cx = int((5 + 0.5) * img.shape[0] / h), int((6 + 0.6) * img.shape[1] / w)
    r, g, b = (int(v) for v in img[cy, cx])
    assert r > 200 and g < 120 and b < 100             # the agent's orange-red triangle
    env.step(0)
    assert not np.array_equal(env.render(), img)
    assert GridWorldEnv(render_mode="ansi").render() is None      # nothing before reset


def test_the_adapters_use_no_private_state_of_the_world_or_env():
    # issue 31: the adapter wrote world._t and read world._rng, the wrapper read u._last and u._obs
    import ast
    from pathlib import Path
    envs = Path(__file__).resolve().parents[1] / "polhom_logic" / "envs"
    bad = []
    for name, owners in (("gymnasium_env.py", {"world"}), ("skill_wrapper.py", {"u", "world"})):
        for node in ast.walk(ast.parse((envs / name).read_text())):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                base = node.value
                owner = base.attr if isinstance(base, ast.Attribute) else getattr(base, "id", None)
                if owner in owners:
                    bad.append(f"{name}:{node.lineno} {owner}.{node.attr}")
    assert not bad, bad


def test_a_minigrid_code_the_task_lacks_lets_a_step_pass_at_the_step_cost():
    import polhom_logic.envs.gymnasium_env  # noqa: F401
    from polhom_logic.domain import ReachDoor
    env = gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms", task=ReachDoor(goal=0), action_codes="minigrid",
                   max_episode_steps=None)
    obs, _ = env.reset(seed=0)
    obs2, r, term, trunc, info = env.step(3)          # MiniGrid's "pickup": REACH DOOR has no such action
    assert obs2 == obs and r == env.unwrapped.world.step_reward and info["no_op"] and not term
