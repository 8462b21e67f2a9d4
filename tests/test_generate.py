"""The world generator (the lifelong agent's worlds without end): valid, connected, seeded, and its errors."""

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.cli import main
from polhom_logic.domain import Cell, GridWorld, ReachDoor, load_map, parse_map
from polhom_logic.domain.grid.generate import FAMILIES, generate_family, generate_map
from polhom_logic.exceptions import ParameterError


def _reachable_everywhere(m) -> bool:
    """Every free cell (floor, doorway, stairway) reachable from any other, stairways joining floors."""
    free = {(f, x, y) for f in range(m.n_floors) for y in range(m.height) for x in range(m.width)
            if m.cells[f, y, x] in (Cell.EMPTY, Cell.DOOR, Cell.UP, Cell.DOWN)
            and not any((o.floor, o.x, o.y) == (f, x, y) for o in m.objects)}
    start = next(iter(free))
    seen, queue = {start}, deque([start])
    while queue:
        f, x, y = queue.popleft()
        nxt = [(f, x + 1, y), (f, x - 1, y), (f, x, y + 1), (f, x, y - 1)]
        if m.cells[f, y, x] == Cell.UP:
            nxt.append((f + 1, x, y))
        if m.cells[f, y, x] == Cell.DOWN:
            nxt.append((f - 1, x, y))
        for c in nxt:
            if c in free and c not in seen:
                seen.add(c)
                queue.append(c)
    return seen == free


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_family_s_worlds_are_valid_connected_and_seeded(family):
    fam = FAMILIES[family]
    texts = set()
    for seed in range(12):
        m = generate_family(family, seed)
        assert parse_map(m.text, name=m.name).render() == m.render()           # the file reads back the same
        assert _reachable_everywhere(m)
        assert fam.floors[0] <= m.n_floors <= fam.floors[1] and fam.objects[0] <= len(m.objects) <= fam.objects[1]
        assert all(len(r) == 2 for r in m.door_rooms)                        # every door joins two rooms
        for f in range(m.n_floors):
            n_rooms = len({int(r) for r in m.rooms[f].flat if r >= 0})
            assert fam.rooms[0] <= n_rooms <= fam.rooms[1]
        GridWorld(m, ReachDoor(goal=len(m.doors) - 1))                        # a task on it builds
        assert generate_family(family, seed).text == m.text
        texts.add(m.text)
    assert len(texts) == 12


@pytest.mark.parametrize("seed", [0, 5, 11])
def test_a_family_world_with_its_floors_given_keeps_every_other_draw(seed):
    m = generate_family("tower", seed)
    for floors in (2, 3):
        g = generate_family("tower", seed, floors=floors)
        assert g.n_floors == floors and g.name == m.name and _reachable_everywhere(g)
        assert (g.width, g.height, len(g.objects), len(g.trash)) == (m.width, m.height, len(m.objects), len(m.trash))
        if floors == m.n_floors:
            assert g.text == m.text
        else:
            assert f"on {floors} floors" in g.text and g.text != m.text


@given(st.integers(0, 10**6), st.integers(1, 6), st.integers(5, 30), st.integers(5, 30), st.integers(0, 3))
@settings(max_examples=40, deadline=None)
def test_any_request_gives_a_valid_world_or_says_why_not(seed, rooms, w, h, objects):
    try:
        m = generate_map(seed=seed, rooms=rooms, size=(w, h), objects=objects, trash=1, obstacles=0.05)
    except ParameterError as exc:
        assert "do not fit" in str(exc) or "no valid layout" in str(exc)
        return
    assert (m.width, m.height) == (w, h) and len(m.objects) == objects and len(m.trash) == 1
    assert len({int(r) for r in m.rooms.flat if r >= 0}) == rooms and len(m.doors) >= rooms - 1
    assert _reachable_everywhere(m)


def test_cells_worlds_have_the_key_corridor_shape():
    """One-cell-wide rooms and doorways diagonally next to doorways (MiniGrid's KeyCorridor): how many of 40 worlds have them."""
    narrow = diagonal = 0
    for seed in range(40):
        m = generate_family("cells", seed)         # every seed draws a world (no "do not fit")
        sizes = np.bincount(m.rooms[0][m.rooms[0] >= 0].ravel())
        widths = [min(np.ptp(xs) + 1, np.ptp(ys) + 1) for ys, xs in (np.nonzero(m.rooms[0] == r) for r in range(len(sizes)))]
        narrow += min(widths) == 1
        doors = {(d.x, d.y) for d in m.doors}
        diagonal += any((x + dx, y + dy) in doors for x, y in doors for dx, dy in ((1, 1), (1, -1)))
    assert (narrow, diagonal) == (39, 19)          # golden: the seeded draws of 40 worlds


@pytest.mark.parametrize("kwargs, message", [
    ({"seed": -1}, "seed: expected an int in 0..9223372036854775807, got -1"),
    ({"seed": 0, "rooms": 0}, "rooms: expected an int in 1..10000, got 0"),
    ({"seed": 0, "size": (4, 9)}, "size: expected each side in 5..256, got 4x9"),
    ({"seed": 0, "size": "big"}, "size: expected (width, height), got 'big'"),
    ({"seed": 0, "obstacles": 0.7}, "obstacles: expected a share in [0, 0.5), got 0.7"),
    ({"seed": 0, "rooms": 12, "size": (11, 11)}, "rooms: 12 rooms of side at least 3 do not fit a 11x11 floor (9x9 inside walls)"),
])
def test_generator_errors_are_pinned(kwargs, message):
    with pytest.raises(ParameterError) as info:
        generate_map(**kwargs)
    assert str(info.value) == message
    with pytest.raises(ParameterError, match="family: expected one of rooms, corridors, open, tower, chores, tiles, cells, got 'caves'"):
        generate_family("caves", 0)


def test_generate_command(tmp_path, capsys):
    out = tmp_path / "house.map"
    assert main(["generate", "--seed", "5", "--rooms", "3", "--size", "15x11", "--floors", "2", "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"{out}: 15x11, 2 floors, 4 doors, 6 rooms, 0 objects, 0 trash cans\n"
    m = load_map(str(out))
    assert m.name == "house" and m.text == generate_map(seed=5, rooms=3, size=(15, 11), floors=2, name="house").text
    assert main(["generate", "--family", "open", "--seed", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["generate", "--family", "open", "--size", "9x9", "--out", str(out)]) == 2
    assert "its parameters come from the family; drop --size" in capsys.readouterr().err
    assert main(["generate", "--size", "nine", "--out", str(out)]) == 2
    assert "expected WIDTHxHEIGHT (e.g. 17x17), got 'nine'" in capsys.readouterr().err
