"""A person's demonstration learns as well as the script: the shipped task taught like a person.

Each seed is one person (`learn.person`): coordinates by eye, with noise inside the grasp
tolerance, 2–5 stop-and-go pieces with pauses of 0.1–1.5 s, overshoots of 5–20 mm and back,
a slight detour on some approaches, and a missed grip (10–15 mm off, closed on nothing, open,
move, close) in the first or the second cycle; or, for the keyboard seeds, arrow keys tapped
and held off the tool readout. `bench/human_demo.py` prints the success rate over more seeds.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from human_support import learns_right, script_size

PERSON_SEEDS = range(20)
KEYBOARD_SEEDS = range(6)


@pytest.fixture(scope="module")
def size(tmp_path_factory: pytest.TempPathFactory) -> int:
    return script_size(tmp_path_factory.mktemp("script"))


@pytest.mark.parametrize("seed", PERSON_SEEDS)
def test_a_persons_demonstration_learns_the_scripts_app(seed: int, size: int,
                                                         tmp_path: Path) -> None:
    """No raw coordinates, the script's size, reproduced, and a full infeed sorted right."""
    outcome = learns_right(tmp_path, seed, size)
    assert outcome.missed, "every person misses one grip"
    assert outcome.ok, outcome.problems


@pytest.mark.parametrize("seed", KEYBOARD_SEEDS)
def test_a_demonstration_by_arrow_keys_learns_the_scripts_app(seed: int, size: int,
                                                              tmp_path: Path) -> None:
    """Taught by taps and holds of the arrow keys, with a missed grip: the same app."""
    outcome = learns_right(tmp_path, seed, size, keyboard=True)
    assert outcome.ok, outcome.problems
