"""`episodic apps show --format svg|png`: the ASM drawn by Graphviz's `dot`.

CI installs the Debian package graphviz and sets EPISODIC_REQUIRE_GRAPHVIZ=1: there a missing
`dot` fails the drawing tests instead of skipping them.
"""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import Result

from episodic_cli.store.asm_picture import back_edges, picture_dot, render_picture
from episodic_cli.store.library import Library

InvokeCli = Callable[..., Result]
LIB = Path(__file__).resolve().parent.parent / "apps_library"
SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture
def dot() -> None:
    """Graphviz's dot is on PATH (required where EPISODIC_REQUIRE_GRAPHVIZ=1)."""
    if shutil.which("dot") is None:
        if os.environ.get("EPISODIC_REQUIRE_GRAPHVIZ") == "1":
            pytest.fail("Graphviz's dot is required here but not installed")
        pytest.skip("Graphviz's dot is not installed")


def shipped():
    return Library(LIB).load("machine_tending")


def test_the_svg_names_every_state(dot: None) -> None:
    """Every learned state, Start, Init, Idle and Exception is a node of the SVG, with its label."""
    app = shipped()
    root = ET.fromstring(render_picture(app, "svg"))
    nodes = {g.findtext(f"{SVG}title") for g in root.iter(f"{SVG}g") if g.get("class") == "node"}
    texts = {t.text for t in root.iter(f"{SVG}text")}
    assert nodes == {s.id for s in app.asm.states} | {"start", "init", "idle", "exception"}
    assert {f"{s.id} · {s.type}" for s in app.asm.states} <= texts


def test_png_is_written_to_the_file(dot: None, invoke: InvokeCli, tmp_path: Path) -> None:
    """-o FILE with --format png writes a PNG image."""
    out = tmp_path / "asm.png"
    result = invoke("apps", "show", "machine_tending", "--format", "png", "-o", str(out),
                    "--library", str(LIB))
    assert (result.exit_code, out.read_bytes()[:8]) == (0, b"\x89PNG\r\n\x1a\n")


def test_svg_goes_to_stdout_without_a_file(dot: None, invoke: InvokeCli) -> None:
    """--format svg without -o prints the SVG document."""
    result = invoke("apps", "show", "machine_tending", "--format", "svg", "--library", str(LIB))
    assert result.exit_code == 0 and result.stdout.rstrip().endswith("</svg>")


def test_png_without_a_file_is_refused(invoke: InvokeCli) -> None:
    """A PNG is not printed on a terminal: exit 2, asking for -o."""
    result = invoke("apps", "show", "machine_tending", "--format", "png", "--library", str(LIB))
    assert (result.exit_code, "-o FILE" in result.stderr) == (2, True)


def test_without_dot_the_message_names_the_package(invoke: InvokeCli, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """No `dot` on PATH: exit 2, the Debian package to install named, no traceback."""
    monkeypatch.setenv("PATH", str(tmp_path))
    result = invoke("apps", "show", "machine_tending", "--format", "svg", "-o",
                    str(tmp_path / "x.svg"), "--library", str(LIB))
    assert result.exit_code == 2
    assert "apt-get install graphviz" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x.svg").exists()


def test_a_loop_is_drawn_as_a_back_edge() -> None:
    """The one transition closing the cycle (s16 back to s2) is dashed and does not pull the
    layout up; the branch on the test result is bold."""
    app = shipped()
    assert back_edges(app.asm) == {("s16", "s2")}
    lines = picture_dot(app).splitlines()
    loop = next(ln for ln in lines if ln.startswith('  "s16" -> "s2"'))
    branch = next(ln for ln in lines if ln.startswith('  "s9" -> "s25"'))
    assert "style=dashed" in loop and "constraint=false" in loop
    assert "penwidth=2" in branch and "tester=result_negative" in branch


def test_a_batch_end_is_drawn_back_to_init() -> None:
    """Each cycle start has a dotted line to Init, as its fixed transition source_empty goes."""
    app = shipped()
    text = picture_dot(app)
    starts = sorted(t.src for t in app.asm.frame() if t.on == "source_empty")
    assert starts and all(f'"{s}" -> "init" [style=dotted' in text for s in starts)
    assert not any(f'"{s}" -> "idle"' in text for s in starts)
