"""`episodic teach`, `learn`, `run` and `apps verify` through the real command line."""

from __future__ import annotations

import json
import shutil

from teach_support import CELL, SCRIPT, cell_variant


def test_teach_headless_learns_and_saves_the_app(run_cli, tmp_path):
    """teach --headless records the script, learns, saves and prints the ASM's summary."""
    lib = tmp_path / "lib"
    done = run_cli(
        "teach",
        str(CELL),
        "--app",
        "mt",
        "--script",
        str(SCRIPT),
        "--headless",
        "--library",
        str(lib),
    )
    assert done.returncode == 0, done.stderr
    assert "1 branch point" in done.stdout
    assert (lib / "mt" / "app.yaml").is_file()
    assert len(list((lib / "mt" / "episodes").glob("*.jsonl"))) == 1


def test_relearning_an_unchanged_app_leaves_its_file_byte_for_byte(run_cli, library):
    """`episodic learn APP` from the stored episode learns exactly what app.yaml holds."""
    path = library.app_path("machine_tending")
    before = path.read_bytes()
    done = run_cli("learn", "machine_tending", "--library", str(library.root))
    assert done.returncode == 0, done.stderr
    assert path.read_bytes() == before


def test_relearning_reproduces_the_app_file_byte_for_byte(run_cli, library):
    """A learned ASM edited by hand is rewritten from the episode exactly as taught."""
    path = library.app_path("machine_tending")
    before = path.read_bytes()
    path.write_text(path.read_text().replace("first: s1", "first: s2"))
    done = run_cli("learn", "machine_tending", "--library", str(library.root))
    assert done.returncode == 0, done.stderr
    after = path.read_bytes()
    strip = [line for line in before.splitlines() if not line.startswith(b"updated:")]
    assert [line for line in after.splitlines() if not line.startswith(b"updated:")] == strip


def test_run_headless_json_report(run_cli, library):
    """run --headless --json prints the run report and exits 0 when completed."""
    done = run_cli("run", "machine_tending", "--headless", "--json", "--library", str(library.root))
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["status"] == "completed" and report["parts_done"] == 6
    assert report["containers"]["good"]["positive"] == 3
    assert set(report) >= {
        "app",
        "cell",
        "cycles",
        "exception",
        "sim_time_s",
        "wall_time_s",
        "mean_cycle_s",
    }


def test_run_parts_stops_after_that_many(run_cli, library):
    """--parts N ends the run once N parts are done."""
    done = run_cli(
        "run",
        "machine_tending",
        "--headless",
        "--json",
        "--parts",
        "2",
        "--library",
        str(library.root),
    )
    assert json.loads(done.stdout)["parts_done"] == 2


def test_run_ending_in_an_exception_exits_1(run_cli, library, tmp_path):
    """An unresolved exception is exit code 1 and named in the report."""
    good = r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3"
    cell = cell_variant(
        tmp_path, **{good: "good:     {kind: tray, at: [580, 380], rows: 1, cols: 1"}
    )
    done = run_cli(
        "run",
        "machine_tending",
        "--headless",
        "--json",
        "--cell",
        str(cell),
        "--library",
        str(library.root),
    )
    assert done.returncode == 1
    assert json.loads(done.stdout)["exception"]["element"] == "good"


def test_bad_tutor_script_names_file_line_col(run_cli, tmp_path):
    """A bad script is file:line:col, exit 2, no traceback."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: 1\nsteps:\n  - jog: {arm: middle, to: home}\n")
    done = run_cli(
        "teach",
        str(CELL),
        "--app",
        "x",
        "--script",
        str(bad),
        "--headless",
        "--library",
        str(tmp_path / "lib"),
    )
    assert done.returncode == 2
    assert f"{bad}:3:" in done.stderr and "Traceback" not in done.stderr


def test_unknown_app_is_exit_2(run_cli, tmp_path):
    """Running an app that is not in the library is bad input."""
    done = run_cli("run", "nope", "--headless", "--library", str(tmp_path))
    assert done.returncode == 2 and "nope" in done.stderr and "Traceback" not in done.stderr


def test_verify_passes_on_the_taught_app(run_cli, library):
    """apps verify reproduces the recorded demonstration."""
    done = run_cli("apps", "verify", "machine_tending", "--library", str(library.root))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "reproduced" in done.stdout


def test_verify_fails_on_an_app_edited_to_be_wrong(run_cli, library, tmp_path):
    """An app whose good parts go to the bad tray does not reproduce its demonstration."""
    path = library.app_path("machine_tending")
    text = path.read_text()
    wrong = text.replace("target: {element: good,", "target: {element: bad,")
    assert wrong != text
    path.write_text(wrong)
    done = run_cli("apps", "verify", "machine_tending", "--library", str(library.root))
    assert done.returncode == 1
    assert "NOT reproduced" in done.stdout


def test_run_works_with_a_broken_plugin_installed(run_cli, library, tmp_path):
    """A plugin that fails on import is reported, and teach/run still work."""
    site = tmp_path / "site"
    pkg = site / "episodic_broken"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("raise RuntimeError('broken on purpose')\n")
    info = site / "episodic_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: episodic-broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[episodic]\nbroken = episodic_broken\n")
    lib = tmp_path / "lib2"
    shutil.copytree(library.root, lib)
    done = run_cli(
        "teach",
        str(CELL),
        "--app",
        "again",
        "--script",
        str(SCRIPT),
        "--headless",
        "--library",
        str(lib),
        pythonpath=[site],
    )
    assert done.returncode == 0, done.stderr
    assert "broken on purpose" in done.stderr and "Traceback" not in done.stderr
    done = run_cli("run", "again", "--headless", "--json", "--library", str(lib), pythonpath=[site])
    assert done.returncode == 0 and json.loads(done.stdout)["status"] == "completed"
