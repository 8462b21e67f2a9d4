import os

import pytest

from polhom_logic.domain import GridWorld, ReachDoor

# the suite's runs are small and its numba cache filled: no background compile per `polhom run`
os.environ.setdefault("POLHOM_NO_WARM", "1")

#: The suite's longest test (the documentation site, ~40 s) is handed out first: pytest-xdist gives the
#: tests to its processes in collection order, and left late it ran alone while the other process idled.
FIRST = ("test_docs_site.py",)


def pytest_collection_modifyitems(items):
    items.sort(key=lambda item: item.path.name not in FIRST)        # stable: every other test keeps its order


@pytest.fixture(scope="session")
def two_rooms():
    return GridWorld("e1_two_rooms", ReachDoor(goal=0))


@pytest.fixture(scope="session")
def four_rooms_door2():
    # door 2 of e1_four_rooms is (12, 8), the goal of the thesis' Table 7.1 (Grid World 2)
    return GridWorld("e1_four_rooms", ReachDoor(goal=2))
