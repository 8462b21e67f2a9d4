"""Skills as options in a Gymnasium env: one wrapper step is the whole option, as run_option runs it."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", exc_type=ImportError)

import polhom_logic.envs.gymnasium_env  # noqa: E402,F401
from polhom_logic.datasets import load_reach_door_skill  # noqa: E402
from polhom_logic.domain import ReachDoor  # noqa: E402
from polhom_logic.exceptions import ParameterError  # noqa: E402
from polhom_logic.reuse import general_options, run_option  # noqa: E402
from polhom_logic.envs.skill_wrapper import SkillOptions  # noqa: E402


def test_a_wrapper_step_is_the_option_run_to_its_end():
    skill = load_reach_door_skill()
    env = SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e4_types_open", task=ReachDoor(goal=1)), skill)
    world = env.env.unwrapped.world
    opts = general_options(skill, world)
    checked = 0
    for s in np.flatnonzero(opts[1].available)[::4]:
        env.reset(seed=0, options={"state": int(s)})
        obs, reward, terminated, truncated, info = env.step(3 + 1)
        end, disc, steps, done = run_option(world, opts[1], int(s), 0.99)
        assert (obs["state"], info["primitive_steps"], terminated) == (end, steps, done)
        assert info["discounted_reward"] == pytest.approx(disc)
        checked += 1
    assert checked > 5


def test_primitives_pass_through_and_bad_input_is_named():
    env = SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e4_types_open"), load_reach_door_skill())
    env.reset(seed=0, options={"state": (4, 6, 1)})
    obs, reward, *_ = env.step(0)
    assert reward == -0.25 and "option" not in _[-1]
    with pytest.raises(ParameterError, match=r"action: expected an int 0..4, got 5"):
        env.step(5)
    with pytest.raises(ParameterError, match=r"bound: expected a positive number of steps, got 0"):
        SkillOptions(gym.make("polhom_logic/GridWorld-v0"), load_reach_door_skill(), bound=0)
    with pytest.raises(ParameterError, match=r"action_codes='polhom'"):
        SkillOptions(gym.make("polhom_logic/GridWorld-v0", action_codes="minigrid"), load_reach_door_skill())


def test_available_states_are_where_the_option_decides():
    env = SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e4_types_open"), load_reach_door_skill())
    u = env.env.unwrapped
    for k in range(2):
        want = []
        for s in range(u.world.n_states):
            u._last = s
            if env.decide(k) is not None:
                want.append(s)
        assert env.available_states(k).tolist() == want and len(want) > 10


def _door1_env():
    return SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms", task=ReachDoor(goal=0),
                                 max_episode_steps=500), load_reach_door_skill())


def test_learning_through_the_wrapper_finds_the_optimum_and_is_seeded():
    from polhom_logic.envs.skill_wrapper import learn_with_options
    env = _door1_env()
    runs = [learn_with_options(env, steps=30_000, seed=3, optimal=96.8, layout_seed=0, eval_every=5000,
                               exploring_starts=True, use_options=use) for use in (True, True, False)]
    a, b, prim = runs
    np.testing.assert_array_equal(a.curve.returns, b.curve.returns)          # same seed, same curve
    assert a.option_calls > 0 and prim.option_calls == 0 and a.option_steps >= a.option_calls
    # the greedy return from the fixed start ends at the optimum: 13 steps of -0.25, the last one +100 at the door
    # (primitives only, at this budget: a path two steps longer)
    assert a.curve.returns[-1] == pytest.approx(100 - 13 * 0.25) and prim.curve.returns[-1] == pytest.approx(96.25)
    # issue 31: the env learner's curve floor was 0.0 whatever the task; it is the task's never-finishing return
    assert a.curve.floor == pytest.approx(-25.0) and env.step_reward == -0.25
    assert a.steps >= 30_000 and len(a.actions) == 3 + len(env.option_names)


@pytest.mark.parametrize("kwargs, message", [
    ({"steps": 0}, r"steps: expected a positive number of primitive steps, got 0"),
    ({"epsilon": 2.0}, r"epsilon: expected a probability in \[0, 1\], got 2.0"),
    ({"alpha": 0.0}, r"alpha: expected a step size in \(0, 1\], got 0.0"),
    ({"actions": [7]}, r"actions: expected primitive actions 0..2, got \[7\]"),
])
def test_learning_errors_are_pinned(kwargs, message):
    from polhom_logic.envs.skill_wrapper import learn_with_options
    args = {"steps": 10, "seed": 0, "optimal": 1.0, **kwargs}
    with pytest.raises(ParameterError, match=message):
        learn_with_options(_door1_env(), **args)
    with pytest.raises(ParameterError, match=r"env: expected a SkillOptions wrapper, got TimeLimit"):
        learn_with_options(gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms"), steps=10, seed=0, optimal=1.0)


def test_a_lattice_started_at_its_top_node_is_run_by_every_node_as_general_options_runs_it():
    """SkillOptions(start="top"): an option is available (may start) only where the lattice's top node decides, and a
    wrapper step runs it as run_option runs general_options(start="top")'s option, by every node once started."""
    from polhom_logic.datasets import load_reach_door_lattice
    lattice = load_reach_door_lattice()
    make = lambda start: SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e1_novel_four_rooms",  # noqa: E731
                                               task=ReachDoor(goal=1)), lattice, start=start)
    top, anywhere = make("top"), make("any")
    world = top.env.unwrapped.world
    opts = general_options(lattice, world, start="top")
    for k, opt in enumerate(opts):
        assert top.available_states(k).tolist() == np.flatnonzero(opt.available).tolist()
        assert set(top.available_states(k)) < set(anywhere.available_states(k))
    for s in np.flatnonzero(opts[1].available)[::3]:
        top.reset(seed=0, options={"state": int(s)})
        obs, reward, terminated, truncated, info = top.step(3 + 1)
        end, disc, steps, done = run_option(world, opts[1], int(s), 0.99)
        assert (obs["state"], info["primitive_steps"], terminated) == (end, steps, done)
    # where only a lower node decides, the option may not start but, once started, goes on by that node's action
    lower = np.flatnonzero(opts[1].continues & ~opts[1].available)
    assert len(lower) > 10
    for s in lower:
        top.env.unwrapped._last = anywhere.env.unwrapped._last = int(s)
        assert top.decide(1) is None and top.decide(1, started=True) == anywhere.decide(1) is not None
    with pytest.raises(ParameterError, match=r"^start: expected 'any' or 'top', got 'bottom'$"):
        make("bottom")
