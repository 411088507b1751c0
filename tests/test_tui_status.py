"""The status bar at a human rate: the clock alone at most 4 times a second, the rest at once."""

from __future__ import annotations

import asyncio

from textual.app import App, ComposeResult

from episodic_cli.tui.panels import StatusBar


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class BarApp(App[None]):
    def __init__(self, clock: Clock) -> None:
        super().__init__()
        self.clock = clock

    def compose(self) -> ComposeResult:
        yield StatusBar(id="status", now=self.clock)


def _run(check) -> None:  # type: ignore[no-untyped-def]
    clock = Clock()

    async def go() -> None:
        app = BarApp(clock)
        async with app.run_test(size=(100, 5)) as pilot:
            await pilot.pause()
            check(app.query_one(StatusBar), clock)

    asyncio.run(go())


def test_the_clock_alone_waits_a_quarter_second() -> None:
    """A new sim time within 0.25 s of the last shown one is not drawn; after that it is."""
    def check(bar: StatusBar, clock: Clock) -> None:
        bar.set(time_s=1.0)
        assert "t      1.0 s" in bar.text
        clock.t += 0.1
        bar.set(time_s=1.5)
        assert "t      1.0 s" in bar.text
        clock.t += 0.2
        bar.set(time_s=1.8)
        assert "t      1.8 s" in bar.text
    _run(check)


def test_a_message_shows_at_once_with_the_time() -> None:
    """A refusal appears at once, even a moment after the last update, with the current time."""
    def check(bar: StatusBar, clock: Clock) -> None:
        bar.set(time_s=1.0)
        clock.t += 0.05
        bar.set(time_s=1.2, message="out of reach")
        assert "out of reach" in bar.text and "t      1.2 s" in bar.text
    _run(check)
