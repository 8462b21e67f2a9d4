"""Map files: the built-in worlds, the format, and one pinned message per fault."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.domain import Cell, list_worlds, load_map, parse_map
from polhom_logic.exceptions import MapError, PolhomError

TINY = """\
; a comment
name: tiny
floor 0:
###D###
#.....#
#..r..#
#######
"""


def test_builtin_worlds_cover_every_experiment():
    names = set(list_worlds())
    assert {"e1_two_rooms", "e1_four_rooms", "e1_novel_two_rooms", "e1_novel_three_rooms", "e1_novel_four_rooms",
            "e3_clean_rooms", "e4_types_open", "e4_types_pillars", "e4_types_walls",
            "e6_objects_two_rooms", "e6_objects_four_rooms", "e6_two_floors"} <= names
    for n in names:
        load_map(n)  # every shipped map validates


def test_training_world_sizes_and_doors():
    a, b = load_map("e1_two_rooms"), load_map("e1_four_rooms")
    assert (a.width, a.height, b.width, b.height) == (17, 17, 17, 17)
    assert [(d.x, d.y) for d in a.doors] == [(8, 8)]
    assert [(d.x, d.y) for d in b.doors] == [(8, 5), (3, 8), (12, 8), (8, 14)]
    for n in ("e1_novel_two_rooms", "e1_novel_three_rooms", "e1_novel_four_rooms"):
        m = load_map(n)
        assert (m.width, m.height) == (20, 20) and m.goal_door is not None


def test_object_worlds_have_the_thesis_positions():
    a, b = load_map("e6_objects_two_rooms"), load_map("e6_objects_four_rooms")
    assert sorted((o.x, o.y) for o in a.objects) == [(8, 3), (13, 13)]
    assert sorted((o.x, o.y) for o in b.objects) == [(4, 4), (4, 12), (12, 4), (12, 12)]
    assert a.trash[0].colour == "green"
    c = load_map("e3_clean_rooms")
    assert sorted(o.colour for o in c.objects) == ["blue", "red"] and c.trash[0].colour == "grey"
    f = load_map("e6_two_floors")
    assert f.n_floors == 2 and (f.cells == Cell.UP).sum() == (f.cells == Cell.DOWN).sum() == 2


def test_parse_tiny_and_rooms():
    m = parse_map(TINY, source="tiny.map")
    assert m.name == "tiny" and m.cells.shape == (1, 4, 7)
    assert [(o.x, o.y, o.colour) for o in m.objects] == [(3, 2, "red")]
    assert m.rooms[0, 1, 1] == m.rooms[0, 2, 5] >= 0 and m.rooms[0, 0, 0] == -1
    assert m.door_rooms[0] == frozenset({int(m.rooms[0, 1, 3])})


def test_room_split_by_wall():
    m = load_map("e1_two_rooms")
    assert m.rooms[0, 5, 5] != m.rooms[0, 12, 5]
    assert m.door_rooms[0] == frozenset({int(m.rooms[0, 5, 5]), int(m.rooms[0, 12, 5])})


@pytest.mark.parametrize(
    "text, message",
    [
        ("floor 0:\n#D#\n#.Q\n###\n", "m.map:3:3: unknown symbol 'Q' (expected one of: # . X D G * T ^ v r g b y p)"),
        ("floor 0:\n#D##\n#.#\n###\n", "m.map:3:4: row has 3 cells, expected 4 like the first row (line 2)"),
        ("floor 0:\n#D#\n#..\n###\n", "m.map:3:3: border cell (2, 1) is '.' (empty); expected a wall '#' (or a doorway)"),
        ("floor 0:\n#####\n#.^.#\n#####\n", "m.map:3:3: stairway up at (2, 1) on floor 0 has no partner: expected 'v' at (2, 1) on floor 1, found no such floor"),
        ("floor 0:\n#####\n#.^.#\n#####\nfloor 1:\n#####\n#...#\n#####\n",
         "m.map:3:3: stairway up at (2, 1) on floor 0 has no partner: expected 'v' at (2, 1) on floor 1, found '.'"),
        ("floor 0:\n#####\n#.v.#\n#####\n", "m.map:3:3: stairway down at (2, 1) on floor 0 has no partner: expected '^' at (2, 1) on floor -1, found no such floor"),
        ("goal: 1,1\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:7: goal (1, 1) on floor 0 is not a door (the cell is '.')"),
        ("goal: 9,9\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:7: goal (9, 9) on floor 0 is not a door (it is outside the map)"),
        ("goal: here\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:7: goal 'here': expected 'X,Y' or 'X,Y,FLOOR' (numbers of at most 9 digits)"),
        # issue 31: a 5,000-digit goal escaped as int()'s "Exceeds the limit (4300 digits)" ValueError
        ("goal: " + "9" * 5000 + ",1\nfloor 0:\n#D#\n#.#\n###\n",
         "m.map:1:7: goal '" + "9" * 40 + "'...: expected 'X,Y' or 'X,Y,FLOOR' (numbers of at most 9 digits)"),
        ("floor 0:\n#G#G#\n#...#\n#####\n", "m.map:2:4: second goal door 'G' at (3, 0); expected at most one (first at (1, 0))"),
        ("colour: red\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:1: unknown key 'colour' (known: name, title, legend, goal)"),
        ("legend: m = object mauve\nfloor 0:\n#D#\n#m#\n###\n", "m.map:1:20: unknown colour 'mauve' (known: red, green, blue, yellow, purple, grey, white, orange, black)"),
        ("legend: m = thing\nfloor 0:\n#D#\n#m#\n###\n", "m.map:1:13: unknown kind 'thing' (known: wall, empty, obstacle, door, goal, tile, trash, up, down, object)"),
        ("legend: m == object\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:9: legend entry 'm == object': expected 'SYMBOL = KIND [COLOUR]' with KIND one of wall, empty, obstacle, door, goal, tile, trash, up, down, object"),
        ("floor 1:\n#D#\n#.#\n###\n", "m.map:1:7: floor number '1': expected 0 (floors are numbered 0, 1, ... in order)"),
        ("name: x\n", "m.map: no map rows: expected a 'floor 0:' line followed by the rows of the map"),
        ("floor 0:\n###\n#D#\n###\n", "m.map: the map has no free cell for the agent to start on"),
        ("just words\nfloor 0:\n#D#\n#.#\n###\n", "m.map:1:1: expected 'key: value' or 'floor 0:' before the map rows, got 'just words'"),
        ("floor 0:\n#D#\n#.#\n###\nfloor 1:\n#D#\n#.#\n", "m.map:5:1: floor 1 has 2 rows, expected 3 like floor 0"),
        ("name: a\nname: b\nfloor 0:\n#D#\n#.#\n###\n", "m.map:2:1: 'name' given twice (first at line 1)"),
    ],
)
def test_map_errors_are_pinned(text, message):
    with pytest.raises(MapError) as info:
        parse_map(text, source="m.map")
    assert str(info.value) == message
    assert isinstance(info.value, PolhomError) and isinstance(info.value, ValueError)


def test_legend_extends_symbols():
    m = parse_map("legend: m = object white\nlegend: t = trash green\nfloor 0:\n#D###\n#m.t#\n#####\n", source="m.map")
    assert m.objects[0].colour == "white" and m.trash[0].colour == "green"


def test_unknown_world_and_missing_file():
    with pytest.raises(MapError, match=r"unknown world 'nowhere': expected a built-in world \(e1_four_rooms, "):
        load_map("nowhere")
    with pytest.raises(MapError, match=r"missing.map: cannot read map file"):
        load_map("/nonexistent/missing.map")


@st.composite
def random_maps(draw):
    w, h = draw(st.integers(4, 8)), draw(st.integers(4, 8))
    inner = draw(st.lists(st.lists(st.sampled_from(".....X#rT"), min_size=w - 2, max_size=w - 2), min_size=h - 2, max_size=h - 2))
    rows = ["#" * w] + ["#" + "".join(r) + "#" for r in inner] + ["#" * w]
    door_x = draw(st.integers(1, w - 2))
    rows[0] = rows[0][:door_x] + "D" + rows[0][door_x + 1:]
    rows[1] = "#." + rows[1][2:] if w > 3 else rows[1]
    return "floor 0:\n" + "\n".join(rows) + "\n"


@given(random_maps())
@settings(max_examples=60, deadline=None)
def test_render_round_trips(text):
    m = parse_map(text, source="r.map")
    again = parse_map("floor 0:\n" + m.render() + "\n", source="r2.map")
    assert np.array_equal(m.cells, again.cells)
    assert m.doors == again.doors and m.objects == again.objects and m.trash == again.trash
