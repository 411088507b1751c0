"""Teaching the shipped task as a person would, seed by seed, and checking what was learned.

`learn.person` plays the shipped tutor script the way a person leads the robot (coordinates
by eye with noise inside the grasp tolerance, stop-and-go pieces, overshoots, a detour, a
missed grip; or, with `keyboard=True`, arrow taps and holds read off the tool readout). The
learner sees only the recording. A demonstration "learns right" when the app has no raw
coordinate where the script meant an element, is the size of the script's app, passes its own
check (replay in the sim and trace), and sorts a full infeed right whatever the tester draws.
Used by tests/test_human_demo.py and bench/human_demo.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from teach_support import CELL, SCRIPT, cell_variant, kinds

from episodic_cli.learn.person import KeyPerson, PersonTutor, play_keys
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.run.library_ops import run_headless
from episodic_cli.run.session import Session
from episodic_cli.run.teaching import Checked, learn_checked
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library

TESTER_SEEDS = (1, 2, 3)  # tester results drawn at random (p = 0.5) with these seeds


@dataclass
class Outcome:
    seed: int
    keyboard: bool
    checked: Checked | None = None
    problems: list[str] = field(default_factory=list)
    missed: list[int] = field(default_factory=list)  # script lines of the missed grips
    demo_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.problems


def demonstrate(lib: Library, name: str, seed: int, keyboard: bool = False) -> tuple[str, list[int],
                                                                                    float]:
    """Record the shipped task as a person with `seed`; the episode's name in the app."""
    k = kinds()
    session = Session(load_cell(str(CELL), k), k, seed=0)
    eid = f"person{seed}{'k' if keyboard else ''}"
    path = lib.episode_path(name, eid)
    script = load_script(SCRIPT)
    session.start_recording(path, episode_id=eid)
    if keyboard:
        person = KeyPerson(session.world, session.lead, robot=session.robot, seed=seed)
        play_keys(session, person, script)
    else:
        tutor = PersonTutor(session.world, session.lead, session.step, robot=session.robot,
                            seed=seed)
        for _ in tutor.ticks(script):
            session.step()
        person = tutor
    session.stop_recording()
    return f"episodes/{path.name}", list(person.missed), session.time


def script_size(tmp: Path) -> int:
    """How many states the shipped script's own demonstration learns."""
    lib = Library(tmp / "script")
    k = kinds()
    session = Session(load_cell(str(CELL), k), k, seed=0)
    path = lib.episode_path("script", "script")
    session.teach(load_script(SCRIPT), path, episode_id="script")
    c = load_cell(str(CELL), k)
    return len(learn_checked(lib, "script", c, k, session.infos, ["episodes/script.jsonl"])
               .app.asm.states)


def learns_right(tmp: Path, seed: int, size: int, keyboard: bool = False,
                 tester_seeds: tuple[int, ...] = TESTER_SEEDS) -> Outcome:
    """Teach as a person with `seed` and say everything that is not right with the result."""
    out = Outcome(seed, keyboard)
    lib = Library(tmp / f"lib{seed}{'k' if keyboard else ''}")
    k = kinds()
    cell = load_cell(str(CELL), k)
    rel, out.missed, out.demo_s = demonstrate(lib, "person", seed, keyboard)
    infos = Session(cell, k).infos
    checked = out.checked = learn_checked(lib, "person", cell, k, infos, [rel])
    asm = checked.app.asm
    points = [s.label for s in asm.states for a in s.actions
              if a.target is not None and "point" in a.target]
    if points:
        out.problems.append(f"raw coordinates where an element was meant: {points}")
    if len(asm.states) != size:
        out.problems.append(f"{len(asm.states)} states, the script's app has {size}")
    if not checked.ok:
        out.problems += checked.findings()
    for ts in tester_seeds:
        variant = cell_variant(tmp, f"cell{seed}_{ts}.yaml", **{
            r"outcomes: \[positive, negative\]": f"p_positive: 0.5, seed: {ts}"})
        report, _ = run_headless(lib, checked.app, load_cell(str(variant), k), k,
                                 max_sim_time=600.0)
        c = report["containers"]
        sorted_right = (report["status"] == "completed" and c["good"]["negative"] == 0
                        and c["bad"]["positive"] == 0
                        and c["good"]["positive"] + c["bad"]["negative"] == 6)
        if not sorted_right:
            why = report["exception"]["reason"] if report["exception"] else report["status"]
            out.problems.append(f"tester seed {ts}: not sorted right ({why}; {c})")
    return out
