"""A MiniGrid layout as a tabular MDP: the env's own transitions, and the skill's options as the wrapper runs them."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("minigrid", exc_type=ImportError)     # minigrid imports gymnasium

import gymnasium as gym  # noqa: E402
from minigrid.core.grid import Grid  # noqa: E402
from minigrid.core.world_object import Box  # noqa: E402

from polhom_logic.datasets import load_reach_door_skill  # noqa: E402
from polhom_logic.envs.minigrid_mdp import minigrid_mdp, minigrid_options  # noqa: E402
from polhom_logic.envs.skill_wrapper import SkillOptions  # noqa: E402
from polhom_logic.exceptions import ParameterError  # noqa: E402
from polhom_logic.learning import value_iteration  # noqa: E402
from polhom_logic.reuse import run_option, smdp_q_learning  # noqa: E402

KEYED = ["left", "right", "forward", "pickup", "toggle"]


def _env(env_id, seed):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env.reset(seed=seed)
    return env


def _doors(u):
    return [o for j in range(u.height) for i in range(u.width) if (o := u.grid.get(i, j)) is not None and o.type == "door"]


def _live(u, doors):
    """The live env's state as the model's attributes name it (objects are checked through ``carrying``)."""
    return (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir),
            sum(1 << k for k, d in enumerate(doors) if d.is_open), sum(1 << k for k, d in enumerate(doors) if d.is_locked),
            None if u.carrying is None else u.carrying.type)


@pytest.mark.parametrize("env_id, seed, actions", [("MiniGrid-MultiRoom-N2-S4-v0", 0, None),
                                                   ("MiniGrid-MultiRoom-N4-S5-v0", 1, None),
                                                   ("MiniGrid-DoorKey-5x5-v0", 1, KEYED),
                                                   ("MiniGrid-DoorKey-6x6-v0", 3, KEYED)])
def test_the_model_follows_the_env_s_own_steps(env_id, seed, actions):
    """A seeded random walk in a second, untouched env, tracked through the model: every step's next state,
    reward (MiniGrid's above 0 where the model pays 1) and episode end agree."""
    kw = {} if actions is None else {"actions": actions}
    model_env, env = _env(env_id, seed), _env(env_id, seed)
    mdp = minigrid_mdp(model_env, **kw)
    at = mdp.attributes
    codes = [{"left": 0, "right": 1, "forward": 2, "pickup": 3, "toggle": 5}[n] for n in mdp.action_names]
    u = env.unwrapped
    doors = _doors(u)
    carried_type = {-1: None}
    rng = np.random.default_rng(0)
    s, ends, rewarded = int(mdp.start_states[0]), 0, 0
    for _ in range(4000):
        a = int(rng.integers(len(codes)))
        _, r, terminated, truncated, _ = env.step(codes[a])
        s2 = int(mdp.next_state[s, a, 0])
        assert bool(mdp.done[s, a, 0]) == terminated
        assert mdp.reward[s, a, 0] == (1.0 if r > 0 else 0.0)
        live = _live(u, doors)
        carried_type.setdefault(int(at["carrying"][s2]), live[5])
        assert (at["x"][s2], at["y"][s2], at["dir"][s2], at["doors_open"][s2], at["doors_locked"][s2]) == live[:5]
        assert carried_type[int(at["carrying"][s2])] == live[5]
        rewarded += r > 0
        if terminated or truncated:
            ends += 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                env.reset(seed=seed)
            doors = _doors(u)            # a reset makes the layout's objects anew
            s2 = int(mdp.start_states[0])
        s = s2
    assert ends > 3 and (rewarded > 0 or "MultiRoom-N4" in env_id)


def test_the_model_s_shortest_episode_and_its_ends():
    """MultiRoom-N2-S4 at seed 0: the Goal is 7 steps from the start (a breadth-first search over the live grid
    finds the same); the ends absorb every action and pay nothing more."""
    mdp = minigrid_mdp(_env("MiniGrid-MultiRoom-N2-S4-v0", 0))
    v = value_iteration(mdp, gamma=0.99).v
    assert v[mdp.start_states[0]] == pytest.approx(0.99 ** 6)
    ends = np.flatnonzero(mdp.terminal_mask)
    assert len(ends) and (mdp.next_state[ends, :, 0] == ends[:, None]).all() and (mdp.reward[ends] == 0).all()
    assert mdp.source["minigrid"] == "MiniGrid-MultiRoom-N2-S4-v0" and mdp.step_reward == 0.0


@pytest.mark.parametrize("env_id, seed, stride, start", [("MiniGrid-MultiRoom-N2-S4-v0", 0, 1, "any"),
                                                         ("MiniGrid-MultiRoom-N4-S5-v0", 0, 9, "any"),
                                                         ("MiniGrid-MultiRoom-N4-S5-v0", 0, 5, "top")])
def test_an_option_on_the_model_is_the_wrapper_s_option(env_id, seed, stride, start):
    """From model states where an option is available (every ``stride``-th, doors open or closed), the option run on
    the model ends where the wrapper's option, run in the live env from the same state, ends, after as many steps —
    also for a lattice whose options start at its top node and go on by every node (``start="top"``)."""
    from polhom_logic.datasets import load_reach_door_lattice
    skill = load_reach_door_skill() if start == "any" else load_reach_door_lattice()
    model_env = _env(env_id, seed)
    mdp = minigrid_mdp(model_env)
    options = minigrid_options(skill, model_env, mdp, start=start)
    if start == "top":           # fewer starts than states it may run through
        assert all(o.continues is not None and (o.available <= o.continues).all() and o.continues.sum() > o.available.sum()
                   for o in options)
    live = SkillOptions(_env(env_id, seed), skill, start=start)
    live.reset(seed=seed)
    u = live.env.unwrapped
    at = mdp.attributes
    checked, opened = 0, 0
    for k, opt in enumerate(options):
        assert opt.name == live.option_names[k]
        for s in np.flatnonzero(opt.available)[::stride]:
            end, _, steps, done = run_option(mdp, opt, int(s), 0.99)
            live.reset(seed=seed)
            u.agent_pos, u.agent_dir = np.array([at["x"][s], at["y"][s]]), int(at["dir"][s])
            for j, door in enumerate(_doors(u)):
                door.is_open = bool(at["doors_open"][s] >> j & 1)
            _, _, terminated, _, info = live.step(live._n_prim + k)
            assert (info["primitive_steps"], terminated) == (steps, done), (k, s)
            assert _live(u, _doors(u))[:4] == (at["x"][end], at["y"][end], at["dir"][end], at["doors_open"][end]), (k, s)
            checked += 1
            opened += at["doors_open"][end] != at["doors_open"][s]
    assert checked >= 25 and opened > 0


def test_learning_the_model_with_the_skill_reaches_the_goal():
    env = _env("MiniGrid-MultiRoom-N2-S4-v0", 0)
    mdp = minigrid_mdp(env)
    opts = minigrid_options(load_reach_door_skill(), env, mdp)
    r = smdp_q_learning(mdp, opts, steps=20_000, gamma=0.99, seed=1, eval_every=5000, episode_starts="any",
                        max_episode_steps=env.unwrapped.max_steps, v_star=value_iteration(mdp, gamma=0.99).v)
    assert r.curve.normalised()[-1] == pytest.approx(1.0) and r.option_calls > 0


def test_bad_input_is_named():
    env = _env("MiniGrid-DoorKey-5x5-v0", 1)
    with pytest.raises(ParameterError, match=r"^actions: 'drop' cannot be modelled"):
        minigrid_mdp(env, actions=["left", "drop"])
    with pytest.raises(ParameterError, match=r"^actions: expected MiniGrid action names or codes .*, got 'jump'"):
        minigrid_mdp(env, actions=["jump"])
    with pytest.raises(ParameterError, match=r"^actions: expected distinct MiniGrid actions"):
        minigrid_mdp(env, actions=["left", 0])
    with pytest.raises(ParameterError, match=r"^max_states: the layout has more than 10 reachable states"):
        minigrid_mdp(env, actions=KEYED, max_states=10)
    with pytest.raises(ParameterError, match=r"^env: expected a MiniGrid env, got TaxiEnv"):
        minigrid_mdp(gym.make("Taxi-v4"))
    with pytest.raises(ParameterError, match=r"^env: a MiniGrid env's layout is known only after reset\(\)"):
        minigrid_mdp(gym.make("MiniGrid-DoorKey-5x5-v0"))
    with pytest.raises(ParameterError, match=r"^mdp: expected the tabular MDP of a MiniGrid env"):
        from polhom_logic.domain import TabularMDP
        minigrid_options(load_reach_door_skill(), env, TabularMDP.from_arrays([[0]], attributes={"i": [0]}))
    other = _env("MiniGrid-DoorKey-5x5-v0", 2)
    with pytest.raises(ParameterError, match=r"^env: its layout is not the one mdp was read from"):
        minigrid_options(load_reach_door_skill(), other, minigrid_mdp(env, actions=KEYED))
    boxed = _env("MiniGrid-DoorKey-5x5-v0", 1)
    g: Grid = boxed.unwrapped.grid
    g.set(1, 3, Box("grey"))
    with pytest.raises(ParameterError, match=r"^actions: 'toggle' cannot be modelled in a layout with boxes"):
        minigrid_mdp(boxed)


def test_the_env_is_left_in_its_start_state():
    env = _env("MiniGrid-DoorKey-6x6-v0", 3)
    u = env.unwrapped
    before = (_live(u, _doors(u)), u.grid.encode().tobytes())
    minigrid_mdp(env, actions=KEYED)
    assert (_live(u, _doors(u)), u.grid.encode().tobytes()) == before and "gen_obs" not in vars(u)
