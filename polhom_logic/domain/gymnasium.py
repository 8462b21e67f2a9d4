"""Gymnasium environments with a discrete model, read as tabular MDPs (the ``gym`` extra).

:func:`gymnasium_model` reads an environment's ``P`` into arrays (the toy-text ones:
Taxi, FrozenLake, CliffWalking), with their action names and default raw attributes;
:meth:`TabularMDP.from_gymnasium <polhom_logic.domain.tabular.TabularMDP.from_gymnasium>`
builds the MDP from it, :func:`gymnasium_mdp` from a registered id.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import ParameterError
from .mdp import blocked_attributes

__all__ = ["gymnasium_model", "gymnasium_mdp", "hole_attributes"]


def gymnasium_model(env, *, actions=None, attributes=None) -> dict:
    """Read the explicit model of a Gymnasium environment with discrete spaces and a ``P`` model.

    Parameters
    ----------
    env : gymnasium.Env
        Wrapped or not; its ``unwrapped.P[s][a]`` lists ``(prob, next_state, reward, terminated)``.
    actions : sequence of int, optional
        Keep only these actions.
    attributes : dict, callable or None
        As for :meth:`~polhom_logic.domain.tabular.TabularMDP.from_gymnasium`.

    Returns
    -------
    dict
        ``arrays`` (next states, probabilities, rewards, ends; equal outcomes merged),
        ``attributes``, ``action_names``, ``actions`` (the kept numbers), ``start_states``
        (where the initial distribution is positive, or ``None``) and ``id``.

    Examples
    --------
    >>> import gymnasium as gym
    >>> m = gymnasium_model(gym.make("FrozenLake-v1"))
    >>> m["arrays"][0].shape, m["action_names"], m["id"]
    ((16, 4, 3), ['LEFT', 'DOWN', 'RIGHT', 'UP'], 'FrozenLake-v1')
    """
    u = getattr(env, "unwrapped", env)
    obs_n = getattr(getattr(u, "observation_space", None), "n", None)
    act_n = getattr(getattr(u, "action_space", None), "n", None)
    P = getattr(u, "P", None)
    if obs_n is None or act_n is None or not isinstance(P, dict):
        raise ParameterError(f"env: expected a Gymnasium environment with Discrete observation and action spaces "
                             f"and a model P[s][a] = [(prob, next_state, reward, terminated)] (the toy-text ones: "
                             f"Taxi, FrozenLake, CliffWalking), got {type(u).__name__}")
    S, A = int(obs_n), int(act_n)
    keep = list(range(A)) if actions is None else [int(a) for a in actions]
    if not keep or any(not 0 <= a < A for a in keep) or len(set(keep)) != len(keep):
        raise ParameterError(f"actions: expected distinct action numbers 0..{A - 1}, got {actions!r}")
    K = max((len(P[s][a]) for s in range(S) for a in keep), default=1)
    nxt = np.repeat(np.arange(S)[:, None, None], len(keep), axis=1).repeat(K, axis=2)
    prob, rew = np.zeros(nxt.shape), np.zeros(nxt.shape)
    done = np.zeros(nxt.shape, dtype=bool)
    for s in range(S):
        for j, a in enumerate(keep):
            merged: dict = {}
            for p, s2, r, term in P[s][a]:
                key = (int(s2), float(r), bool(term))
                merged[key] = merged.get(key, 0.0) + float(p)
            for k, ((s2, r, term), p) in enumerate(merged.items()):
                nxt[s, j, k], prob[s, j, k], rew[s, j, k], done[s, j, k] = s2, p, r, term
    spec_id = getattr(getattr(env, "spec", None), "id", None) or type(u).__name__
    starts = None
    if getattr(u, "initial_state_distrib", None) is not None:
        starts = np.flatnonzero(np.asarray(u.initial_state_distrib) > 0)
    names = _GYM_ACTIONS.get(type(u).__name__, [f"a{i}" for i in range(A)])
    return {"arrays": (nxt, prob, rew, done), "attributes": _gym_attributes(u, S, attributes), "id": spec_id,
            "action_names": [names[a] for a in keep], "actions": keep, "start_states": starts}


def gymnasium_mdp(spec: str, *, actions=None, blocked: bool = False):
    """The MDP of a registered Gymnasium environment id (``"Taxi-v4"``, ``"gym:FrozenLake-v1"``).

    Parameters
    ----------
    spec : str
        An environment id, optionally prefixed ``gym:``.
    actions : sequence of int or str, optional
        Keep only these actions (numbers, or the names :meth:`~polhom_logic.domain.tabular.TabularMDP.from_gymnasium` gives).
    blocked : bool
        Add :func:`blocked_attributes`, and on FrozenLake :func:`hole_attributes` too (what
        the shipped ``frozenlake`` grammar reads).

    Returns
    -------
    polhom_logic.domain.tabular.TabularMDP

    Examples
    --------
    >>> lake = gymnasium_mdp("gym:FrozenLake-v1")
    >>> lake.n_states, lake.stochastic, sorted(lake.attributes)
    (16, True, ['col', 'row', 'tile'])
    """
    try:
        import gymnasium as gym
    except ImportError:
        raise ParameterError(f"{spec}: a Gymnasium environment needs Gymnasium: pip install 'polhom_logic[gym]'") from None
    env_id = spec[4:] if spec.startswith("gym:") else spec
    if env_id not in gym.registry:
        near = sorted(k for k in gym.registry if k.split("-")[0].lower() == env_id.split("-")[0].lower())
        raise ParameterError(f"{spec}: not a registered Gymnasium environment id"
                             + (f" (did you mean {', '.join(near)}?)" if near else ""))
    env = gym.make(env_id)
    keep = None
    if actions is not None:
        names = _GYM_ACTIONS.get(type(env.unwrapped).__name__, [])
        keep = []
        for a in actions:
            a = str(a).strip()
            if a.isdigit():
                keep.append(int(a))
            elif a.upper() in names:
                keep.append(names.index(a.upper()))
            else:
                raise ParameterError(f"actions: expected action numbers or names ({', '.join(names) or 'numbers only'}), "
                                     f"got {a!r}")
    from .tabular import TabularMDP          # here: tabular reads its models with this module
    mdp = TabularMDP.from_gymnasium(env, actions=keep)
    if not blocked:
        return mdp
    near = hole_attributes(mdp) if type(env.unwrapped).__name__ == "FrozenLakeEnv" else {}
    return mdp.with_attributes({**near, **blocked_attributes(mdp)})


def hole_attributes(mdp) -> dict:
    """``hole_north``, ``hole_south``, ``hole_east``, ``hole_west``: 1 where that neighbouring cell of a FrozenLake
    map is a hole (the map's edge is none).

    Parameters
    ----------
    mdp : TabularMDP
        A FrozenLake MDP (:meth:`TabularMDP.from_gymnasium <polhom_logic.domain.tabular.TabularMDP.from_gymnasium>`):
        its ``row``, ``col`` and ``tile`` attributes (``"SFHG".index`` of the cell's letter).

    Returns
    -------
    dict of ndarray

    Examples
    --------
    >>> lake = gymnasium_mdp("FrozenLake-v1")                  # SFFF / FHFH / FFFH / HFFG
    >>> near = hole_attributes(lake)
    >>> [int(near[k][0]) for k in ("hole_north", "hole_south", "hole_east", "hole_west")]
    [0, 0, 0, 0]
    >>> [int(near[k][1]) for k in ("hole_north", "hole_south", "hole_east", "hole_west")]   # (0, 1): a hole below
    [0, 1, 0, 0]
    """
    at = getattr(mdp, "attributes", {})
    missing = [k for k in ("row", "col", "tile") if k not in at]
    if missing:
        raise ParameterError(f"mdp: expected a FrozenLake MDP's row, col and tile attributes, "
                             f"{', '.join(missing)} missing (it has: {', '.join(at) or 'none'})")
    row, col = np.asarray(at["row"], dtype=np.int64), np.asarray(at["col"], dtype=np.int64)
    hole = np.zeros((row.max() + 3, col.max() + 3), dtype=bool)          # padded: the edge is no hole
    hole[row + 1, col + 1] = np.asarray(at["tile"]) == 2                 # "SFHG".index("H")
    r, c = row + 1, col + 1
    return {"hole_north": hole[r - 1, c].astype(np.int64), "hole_south": hole[r + 1, c].astype(np.int64),
            "hole_east": hole[r, c + 1].astype(np.int64), "hole_west": hole[r, c - 1].astype(np.int64)}


_GYM_ACTIONS = {
    "TaxiEnv": ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"],
    "FrozenLakeEnv": ["LEFT", "DOWN", "RIGHT", "UP"],
    "CliffWalkingEnv": ["UP", "RIGHT", "DOWN", "LEFT"],
}


def _gym_attributes(u, S: int, attributes) -> dict:
    if isinstance(attributes, dict):
        return attributes
    if callable(attributes):
        rows = [attributes(s) for s in range(S)]
        if not all(isinstance(r, dict) for r in rows):
            raise ParameterError("attributes: expected the function to return a dict of numbers for every state")
        return {k: [r.get(k) for r in rows] for k in rows[0]}
    if attributes is not None:
        raise ParameterError(f"attributes: expected a dict of arrays, a function of a state id or None, "
                             f"got {type(attributes).__name__}")
    if hasattr(u, "decode") and type(u).__name__ == "TaxiEnv":
        rows = [tuple(u.decode(s)) for s in range(S)]
        return {k: [r[i] for r in rows] for i, k in enumerate(("taxi_row", "taxi_col", "passenger", "destination"))}
    ncol = getattr(u, "ncol", None) or (getattr(u, "shape", None) or (None, None))[1]
    if ncol:
        out = {"row": np.arange(S) // ncol, "col": np.arange(S) % ncol}
        desc = getattr(u, "desc", None)
        if desc is not None and type(u).__name__ == "FrozenLakeEnv":
            letters = np.asarray(desc).astype("U1").ravel()
            out["tile"] = np.array(["SFHG".index(c) for c in letters])
        return out
    return {"state": np.arange(S)}
