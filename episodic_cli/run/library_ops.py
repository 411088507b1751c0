"""Teaching, learning and running apps against the apps library (teach, learn and save an app;
run a saved one into a report): the glue the CLI and TUI share. The `episodic apps` commands
are cli/apps.py; the library itself is store/library.py."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.run.executor_rules import DRIVING, EXCEPTION, STOPPED, ExceptionKind
from episodic_cli.run.journal import Journal
from episodic_cli.run.report import run_report
from episodic_cli.run.session import Session
from episodic_cli.store.app_file import App, ElementNeed
from episodic_cli.store.library import Library

if TYPE_CHECKING:
    from episodic_cli.learn.episode import ElementInfo
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.model.asm import Asm
    from episodic_cli.run.executor import Executor

# The learner and the tutor scripts are imported where they are used: a headless run of an
# app needs neither, and it is a whole process, of which they cost a tenth.

REFILL_S = 5.0  # sim seconds the headless operator takes to bring a full infeed


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def app_from_episodes(
    library: Library,
    name: str,
    cell: Cell,
    session_infos: Mapping[str, ElementInfo],
    episodes: list[str],
    previous: App | None = None,
) -> App:
    """Learn the ASM from the app's stored episodes (relative names) and build the App."""
    paths = [library.app_dir(name) / e for e in episodes]
    from episodic_cli.learn.episode import read_episode
    from episodic_cli.learn.learner import learn

    asm = learn([read_episode(p) for p in paths])
    needs = needs_for(asm, session_infos)
    return App(
        name=name,
        cell=cell.name,
        cell_file=library.cell_ref(cell.path),
        elements=needs,
        asm=asm,
        episodes=tuple(episodes),
        allowed_extra=dict(previous.allowed_extra) if previous else {},
        created=previous.created if previous else _now(),
        updated=_now(),
    )


def asm_elements(asm: Asm) -> set[str]:
    """The elements an ASM acts on or conditions on: what a cell must have to run it."""
    used: set[str] = {lit.element for lit in asm.trigger.literals}
    for st in asm.states:
        if st.arm:
            used.add(st.arm)
        for a in st.actions:
            if a.element:
                used.add(a.element)
            if a.target and a.target.get("element"):
                used.add(a.target["element"])
    for t in asm.transitions:
        used |= {lit.element for lit in t.condition.literals}
    for st in asm.states:
        used |= {el for el, _ in st.allowed}  # the app file names every element it mentions
    return used


def needs_for(asm: Asm, infos: Mapping[str, ElementInfo]) -> dict[str, ElementNeed]:
    used = asm_elements(asm)
    return {n: ElementNeed(i.kind, i.machine) for n, i in sorted(infos.items()) if n in used}


def teach_headless(
    library: Library,
    name: str,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    script: TutorScript,
    seed: int = 0,
    add: bool = False,
    force: bool = False,
) -> App:
    """Record the script's demonstration, learn it, check it, save the app with its episode
    (run.teaching.NotSaved when the check fails and `force` is not given)."""
    return teach_on(Session(cell, kinds, seed=seed), library, name, cell, script, add, force)


def teach_on(session: Session, library: Library, name: str, cell: Cell,
             script: TutorScript, add: bool = False, force: bool = False) -> App:
    """Teach on any session (the sim here, a served cell over a bus): `run.teaching.teach_on`,
    returning the saved app."""
    from episodic_cli.run import teaching

    checked, _ = teaching.teach_on(session, library, name, cell, script, add, force)
    return checked.app


def relearn(library: Library, name: str, episodes: list[str] | None = None) -> App:
    """Learn an app again from its stored episodes (same episodes → same app file)."""
    app = library.load(name)
    eps = list(episodes) if episodes else list(app.episodes)
    paths = [library.app_dir(name) / e for e in eps]
    from episodic_cli.learn.episode import read_episode
    from episodic_cli.learn.learner import learn

    asm = learn([read_episode(p) for p in paths])
    new = replace(app, asm=asm, episodes=tuple(eps))
    if new != app:
        new = replace(new, updated=_now())
        library.save(new, what=f"relearn: from {len(eps)} episode(s)")
    return new


def run_headless(
    library: Library,
    app: App,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    parts: int | None = None,
    max_sim_time: float = 3600.0,
    seed: int = 0,
    on_exception: str = "stop",
    progress: Callable[[Executor], None] | None = None,
    batches: int | None = 1,
    journal: Journal | bool | None = None,
) -> tuple[dict[str, Any], App]:
    """Run an app in the sim until done; answer exceptions as asked. Returns the report.

    `journal=True` journals the run under the library (run.journal); a Journal given is one
    being resumed (run.runs.resume_plan)."""
    session = Session(cell, kinds, seed=seed)
    if journal is True:
        from episodic_cli.run.runs import start_journal

        journal = start_journal(library, app, cell.path, seed, {
            "parts": parts, "max_sim_time": max_sim_time, "on_exception": on_exception,
            "batches": batches}, dt=session.world.dt)
    j = journal if isinstance(journal, Journal) else None
    try:
        return drive_run(library, app, cell, session, parts, max_sim_time, on_exception,
                         progress, batches=batches, journal=j)
    finally:
        if j is not None:
            j.close()


def drive_run(
    library: Library,
    app: App,
    cell: Cell,
    session: Session,
    parts: int | None = None,
    max_sim_time: float = 3600.0,
    on_exception: str = "stop",
    progress: Callable[[Executor], None] | None = None,
    on_held: Callable[[Session, str], bool] | None = None,
    batches: int | None = 1,
    journal: Journal | None = None,
) -> tuple[dict[str, Any], App]:
    """The headless run loop, on any session (the sim here, a served cell over a bus):
    step until settled, answer each exception as asked, report. `on_held(session, status)`
    is asked first after each stretch and says whether to go on (a bus that went down).
    A `journal` records every decision (or, resuming, replays them)."""
    from episodic_cli.run.operator import Operator

    extra = {k: set(v) for k, v in app.allowed_extra.items()}
    ex = session.start_run(app.asm, extra, parts=parts, batches=batches)
    operator = Operator(session, library, app, journal=journal)
    port = session.world
    if journal is not None:
        journal.attach(port, ex)
    wall0 = time.perf_counter()
    end_tick = port.tick + round(max_sim_time / port.dt)
    fix_script = None
    if on_exception.startswith("learn:"):
        from episodic_cli.learn.tutor_script import load_script

        fix_script = load_script(on_exception[6:])
    error: str | None = None
    while True:
        remaining = (end_tick - port.tick) * port.dt
        status = session.run_until_settled(min(remaining, 10.0))
        if progress is not None:
            progress(ex)
        if on_held is not None and getattr(session, "held", None) is not None:
            if on_held(session, status):
                continue
            break
        if status == EXCEPTION and ex.exception is not None:
            answer = None
            if on_exception == "continue":
                if ex.exception.kind != ExceptionKind.EVENT:
                    break  # allowing an event cannot make an impossible command possible
                answer = operator.continue_run()
            elif fix_script is not None:
                answer = operator.learn_script(fix_script)
            if answer is None:
                break
            if answer.error is not None:
                error = answer.error
                break
            continue
        if port.tick < end_tick and ex.waiting_for_trigger:
            # A shift: after a batch the operator refills the source and the run goes on.
            # A person takes a while to bring the next tray; the cell settles meanwhile (the
            # last part comes to rest in its tray while the run waits in Init).
            session.step(min(round(REFILL_S / port.dt), max(end_tick - port.tick, 1)))
            refusal = session.refill()
            if refusal is None:
                continue
            error = f"cannot start the next batch: {refusal}"
            break
        if status not in DRIVING or port.tick >= end_tick:
            break
    timed_out = ex.driving and port.tick >= end_tick
    if ex.driving:
        ex.status = STOPPED
    report = run_report(operator.app.name, cell.name, ex, port.tick * port.dt,
                        time.perf_counter() - wall0)
    if timed_out:  # an app that would loop for ever ends here, and says so
        report["stopped_because"] = (f"the run reached its limit of {max_sim_time:g} s of sim "
                                     "time (--max-sim-time)")
    if error is not None:
        report["error"] = error
    report["saved"] = list(operator.saved)
    if journal is not None:
        report["run"] = {"id": journal.id, "journal": str(journal.path)}
        journal.end(report)
    return report, operator.app


def app_after_fix(
    library: Library, app: App, infos: Mapping[str, ElementInfo], asm: Asm, fix_episode: Path
) -> App:
    """The app once a fix is learned: the new ASM, the fix's episode, what it now needs."""
    rel = fix_episode.relative_to(library.app_dir(app.name)).as_posix()
    return replace(app, asm=asm, episodes=(*app.episodes, rel), updated=_now(),
                   elements=needs_for(asm, infos))
