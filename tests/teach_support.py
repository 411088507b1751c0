"""Teaching in the real sim for end-to-end tests: the shipped cell, script variants."""

from __future__ import annotations

import re
from pathlib import Path

from episodic_cli.learn.episode import read_episode
from episodic_cli.learn.learner import learn
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.model.asm import Asm
from episodic_cli.plugins import list_entry_points, load_plugins
from episodic_cli.run.session import Session
from episodic_cli.store.cell_file import load_cell

ROOT = Path(__file__).resolve().parent.parent
CELL = ROOT / "cells" / "machine_tending.yaml"
SCRIPT = ROOT / "cells" / "machine_tending.teach.yaml"
FIRST_PARTY = ("episodic-tending", "episodic-yumi")


def kinds():
    eps = [ep for ep in list_entry_points() if ep.dist and ep.dist.metadata["Name"] in FIRST_PARTY]
    return load_plugins(entry_points=eps, report=False).kinds


def cell_variant(tmp: Path, name: str = "cell.yaml", **replace: str) -> Path:
    """The shipped cell with some lines rewritten (regex → replacement)."""
    text = CELL.read_text()
    for pattern, repl in replace.items():
        text, n = re.subn(pattern, repl, text)
        assert n, f"pattern {pattern!r} not in the shipped cell"
    out = tmp / name
    out.write_text(text)
    return out


def script_variant(tmp: Path, text: str, name: str = "script.yaml") -> Path:
    out = tmp / name
    out.write_text(text)
    return out


def teach(tmp: Path, script: Path = SCRIPT, cell: Path = CELL, seed: int = 0) -> tuple[Asm, Path]:
    """Record the script in the sim, learn from the episode alone."""
    c = load_cell(str(cell), kinds())
    session = Session(c, kinds(), seed=seed)
    path = session.teach(load_script(script), tmp / "episode.jsonl", episode_id="demo")
    return learn([read_episode(path)]), path


def swap_sort(text: str) -> str:
    """The shipped script with the good and bad trays' parts swapped (bad part first)."""
    return (
        text.replace("element: good,", "element: GOOD,")
        .replace("element: bad,", "element: good,")
        .replace("element: GOOD,", "element: bad,")
    )
