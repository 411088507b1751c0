"""Record a run of episodic's executor as the inputs of its exported chart, and replay them.

The recording is what the cell told the executor, in order: the element states at the start,
every element event (with the command that caused it), and the cell's reports the chart takes
as events — an arm's move reached its goal (`cell.reached.<arm>`, the arm's motion status after
each world step), whether a source has a part to give (`cell.part.<el>` / `cell.no_part.<el>`,
asked of the cell after each world step) and, when the executor stopped on a refused command
or a timeout, `cell.refused` / `cell.timeout` at that point. Nothing of the executor's own
decisions goes into the inputs except those last two; its states entered are the expectation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from statemachine.io import load

from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.run.chart import Chart
from episodic_cli.run.executor import EXCEPTION, INIT, RUNNING
from episodic_cli.run.session import Session
from episodic_cli.store.app_file import App
from episodic_cli.store.cell_file import load_cell

Input = tuple[str, dict[str, Any]]


@dataclass
class Recording:
    inputs: list[Input] = field(default_factory=list)
    entered: list[str] = field(default_factory=list)  # the executor's states, in order
    status: str = INIT
    stopped_at: int | None = None  # the input during which the executor stopped


@dataclass
class Replay:
    entered: list[str] = field(default_factory=list)  # the chart's learned states, in order
    exception_at: int | None = None
    ended: bool = False  # back in Init after a batch (its source ran out), or in Idle


def record_run(app: App, cell: Path, kinds: Any, chart: Chart,
               max_sim_s: float = 600.0) -> Recording:
    """Run the app tick by tick in the sim (as Session.step does) and record the inputs."""
    session = Session(load_cell(str(cell), kinds), kinds)
    world = session.world
    extra = {k: set(v) for k, v in app.allowed_extra.items()}
    ex = session.start_run(app.asm, extra)  # subscribes first: sees each event before us
    rec = Recording()
    for el in chart.elements:
        rec.inputs.append((f"{el}.{world.elements[el].state}", {"command": None}))
    supply: dict[str, bool] = {}

    def observe_supply() -> None:
        for el, slot in chart.sources:
            has = not isinstance(world.resolve(el, slot), str)
            if supply.get(el) != has:
                supply[el] = has
                rec.inputs.append((f"cell.{'part' if has else 'no_part'}.{el}", {}))

    def on_event(ev: ChangeEvent) -> None:
        rec.inputs.append((f"{ev.element}.{ev.dst}", {"command": ev.command}))
        if ex.status == EXCEPTION and rec.stopped_at is None:
            rec.stopped_at = len(rec.inputs) - 1

    going: set[str] = set()  # arms with a move goal not yet reached

    def on_command(cmd: Command, refusal: str | None) -> None:
        if cmd.element in chart.arms and refusal is None:
            going.add(cmd.element)

    observe_supply()
    world.subscribe(on_event)
    world.subscribe_commands(on_command)
    end = world.tick + round(max_sim_s / world.dt)
    while ex.status in (INIT, RUNNING) and world.tick < end:
        world.step()
        observe_supply()
        for arm in sorted(going):
            m = world.motion(arm)
            if m.reached and not m.busy:
                going.discard(arm)
                rec.inputs.append((f"cell.reached.{arm}", {}))
        ex.tick()
        if ex.status == EXCEPTION and rec.stopped_at is None:
            kind = ex.exception.kind if ex.exception else "event"
            rec.inputs.append(("cell.timeout" if kind == "timeout" else "cell.refused", {}))
            rec.stopped_at = len(rec.inputs) - 1
    rec.entered = list(ex.history)
    rec.status = ex.status
    return rec


class _Listener:
    def __init__(self, learned: set[str]) -> None:
        self.learned = learned
        self.replay = Replay()
        self.index = -1

    def on_enter_state(self, target: Any) -> None:
        sid = target.id
        if sid in self.learned:
            self.replay.entered.append(sid)
        elif sid == "exception" and self.replay.exception_at is None:
            self.replay.exception_at = self.index
        elif sid == "idle" or (sid == "init" and self.replay.entered):
            self.replay.ended = True


def replay(scxml: str, chart: Chart, inputs: list[Input]) -> Replay:
    """Feed the inputs to the chart loaded in python-statemachine (not trusted)."""
    machine = load(scxml, format="scxml")
    learned = set(chart.asm_states) - {"start", "system_config", "init", "idle", "exception"}
    listener = _Listener(learned)
    sm = machine(listeners=[listener])
    for i, (name, data) in enumerate(inputs):
        listener.index = i
        sm.send(name, **data)
    return listener.replay


def differences(rec: Recording, rp: Replay) -> list[str]:
    """How the chart's replay differs from the executor's run (empty: the same run)."""
    out = []
    if rp.entered != rec.entered:
        n = next((i for i, (a, b) in enumerate(zip(rec.entered, rp.entered, strict=False))
                  if a != b), min(len(rec.entered), len(rp.entered)))
        out.append(f"states differ at #{n}: executor {rec.entered[n:n + 3]}, "
                   f"chart {rp.entered[n:n + 3]}")
    if rp.exception_at != rec.stopped_at:
        out.append(f"exception at input {rp.exception_at}, executor stopped at {rec.stopped_at}")
    if rp.ended != (rec.status == "completed"):
        out.append(f"chart ended: {rp.ended}, executor {rec.status}")
    return out
