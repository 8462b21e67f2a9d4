import pytest

from polhom_logic.domain import GridWorld, ReachDoor


@pytest.fixture(scope="session")
def two_rooms():
    return GridWorld("e1_two_rooms", ReachDoor(goal=0))


@pytest.fixture(scope="session")
def four_rooms_door2():
    # door 2 of e1_four_rooms is (12, 8), the goal of the thesis' Table 7.1 (Grid World 2)
    return GridWorld("e1_four_rooms", ReachDoor(goal=2))
