import os

import pytest

from polhom_logic.domain import GridWorld, ReachDoor

# the suite's runs are small and its numba cache filled: no background compile per `polhom run`
os.environ.setdefault("POLHOM_NO_WARM", "1")


@pytest.fixture(scope="session")
def two_rooms():
    return GridWorld("e1_two_rooms", ReachDoor(goal=0))


@pytest.fixture(scope="session")
def four_rooms_door2():
    # door 2 of e1_four_rooms is (12, 8), the goal of the thesis' Table 7.1 (Grid World 2)
    return GridWorld("e1_four_rooms", ReachDoor(goal=2))
