"""The TUI's sim clock: wall time × speed in ticks, stepped in chunks, never racing."""

from __future__ import annotations

from episodic_cli.tui.clock import MAX_FLAT_OUT_TICKS, SimClock


class Wall:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def clock() -> tuple[SimClock, Wall, list[int]]:
    wall, chunks = Wall(), []
    return SimClock(chunks.append, 100.0, now=wall), wall, chunks


def test_one_wall_second_is_100_ticks_at_1x_in_chunks() -> None:
    """Pumped 50 times over a second, the clock steps 100 ticks, 2 per pump."""
    c, wall, chunks = clock()
    c.start()
    for _ in range(50):
        wall.t += 0.02
        c.pump()
    assert sum(chunks) == 100 and set(chunks) == {2}


def test_a_paused_clock_steps_nothing() -> None:
    """While paused, wall time passes and no tick is stepped; resuming does not catch up."""
    c, wall, chunks = clock()
    wall.t += 5.0
    c.pump()
    c.start()
    wall.t += 0.1
    c.pump()
    assert sum(chunks) == 10


def test_speed_multiplies_the_ticks() -> None:
    """At 5× a wall second is 500 ticks."""
    c, wall, chunks = clock()
    c.faster()
    c.faster()
    c.start()
    for _ in range(10):
        wall.t += 0.1
        c.pump()
    assert c.speed == 5.0 and sum(chunks) == 500


def test_a_stall_drops_the_backlog_beyond_a_second() -> None:
    """After the UI stalls for 10 s the clock steps one second's worth, not ten."""
    c, wall, chunks = clock()
    c.start()
    wall.t += 10.0
    c.pump()
    assert sum(chunks) == 100


def test_max_speed_is_bounded_per_pump() -> None:
    """As fast as possible still returns to the UI: a pump steps a bounded number of ticks."""
    c, wall, chunks = clock()
    for _ in range(3):
        c.faster()
    assert c.speed is None
    c.start()
    c.pump()
    assert 0 < sum(chunks) <= MAX_FLAT_OUT_TICKS
