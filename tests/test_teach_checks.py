"""Learning checks itself and loses no work: `teach` and `learn` through the real command line."""

from __future__ import annotations

from pathlib import Path

from teach_support import CELL, SCRIPT, cell_variant

from episodic_cli.store.library import Library
from episodic_cli.store.recordings import unlearned


def _teach(run_cli, lib: Path, *extra: str, app: str = "mt"):
    return run_cli("teach", str(CELL), "--app", app, "--script", str(SCRIPT), "--headless",
                   "--library", str(lib), *extra)


def _swapped_results(tmp: Path) -> Path:
    """The shipped cell whose tester gives negative first: not what was demonstrated."""
    return cell_variant(tmp, "swapped.yaml",
                        **{r"outcomes: \[positive, negative\]": "outcomes: [negative, positive]"})


def test_teach_says_the_app_reproduces_its_demonstration(run_cli, tmp_path: Path) -> None:
    """A good demonstration is checked by replay and the check is reported with the save."""
    done = _teach(run_cli, tmp_path / "lib")
    assert done.returncode == 0, done.stderr
    assert "checked: it reproduces its 1 episode(s)" in done.stdout


def test_teaching_into_an_existing_app_says_what_it_replaces(run_cli, tmp_path: Path) -> None:
    """The second teach under one name names the app it replaces and how to add instead."""
    _teach(run_cli, tmp_path / "lib")
    done = _teach(run_cli, tmp_path / "lib")
    assert done.returncode == 0, done.stderr
    assert "replaces the app 'mt' (21 states, 1 episode(s)" in done.stdout
    assert "--add" in done.stdout


def test_teach_add_learns_from_the_old_and_the_new_demonstration(run_cli, tmp_path) -> None:
    """--add keeps the app's episodes and learns from them and the new one together."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    done = _teach(run_cli, lib, "--add")
    assert done.returncode == 0, done.stderr
    app = Library(lib).load("mt")
    assert len(app.episodes) == 2 and len(app.asm.states) == 21
    assert all(len(s.provenance) >= 2 for s in app.asm.states)


def test_an_app_that_does_not_reproduce_is_not_saved_and_its_recording_stays(
        run_cli, tmp_path: Path) -> None:
    """Learned for a cell whose tester answers otherwise: exit 1, why, how to save, no app."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    episode = next((lib / "mt" / "episodes").glob("*.jsonl"))
    done = run_cli("learn", "other", str(episode), "--cell", str(_swapped_results(tmp_path)),
                   "--library", str(lib))
    assert done.returncode == 1
    assert "NOT saved: learned 21 states; it does NOT reproduce 1 of 1 episode(s)" in done.stderr
    assert "tester: demonstrated" in done.stderr and "--force" in done.stderr
    assert not (lib / "other" / "app.yaml").exists()
    assert unlearned(lib / "other") == [f"episodes/{episode.name}"]


def test_force_saves_an_app_that_does_not_reproduce(run_cli, tmp_path: Path) -> None:
    """--force is the explicit confirmation: saved, and the problems still printed."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    episode = next((lib / "mt" / "episodes").glob("*.jsonl"))
    done = run_cli("learn", "other", str(episode), "--cell", str(_swapped_results(tmp_path)),
                   "--force", "--library", str(lib))
    assert done.returncode == 0, done.stderr
    assert "saved although" in done.stderr
    assert Library(lib).load("other").episodes == (f"episodes/{episode.name}",)


def test_learning_a_new_app_needs_the_cell(run_cli, tmp_path: Path) -> None:
    """An app not saved yet is learned only with --cell: a clear message, exit 2."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    episode = next((lib / "mt" / "episodes").glob("*.jsonl"))
    done = run_cli("learn", "fresh", str(episode), "--library", str(lib))
    assert done.returncode == 2
    assert "give --cell CELL" in done.stderr and "Traceback" not in done.stderr


def test_a_recording_cut_short_is_recovered_and_learned(run_cli, tmp_path: Path) -> None:
    """A `.partial` recording (killed mid-demonstration) is closed and learned by `learn`."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    episode = next((lib / "mt" / "episodes").glob("*.jsonl"))
    cut = tmp_path / "cut" / "episodes" / (episode.stem + ".jsonl.partial")
    cut.parent.mkdir(parents=True)
    text = episode.read_text()
    lines = text.splitlines(keepends=True)
    cut.write_text("".join(lines[:-3]) + lines[-3][:10])  # no end record, a torn last line
    done = run_cli("learn", "cut", str(cut), "--cell", str(CELL), "--force",
                   "--library", str(lib))
    assert done.returncode == 0, done.stderr
    assert "recovered" in done.stderr
    assert Library(lib).load("cut").asm.states


def test_the_library_keeps_recordings_cut_short(tmp_path: Path) -> None:
    """Sweeping temp files leaves an old `.partial` recording where it is."""
    lib = Library(tmp_path / "lib")
    partial = tmp_path / "lib" / "x" / "episodes" / "1.jsonl.partial"
    partial.parent.mkdir(parents=True)
    partial.write_text('{"type": "episode"}\n')
    lib.sweep(older_than=0.0)
    assert partial.exists() and unlearned(tmp_path / "lib" / "x") == ["episodes/1.jsonl.partial"]


def test_apps_list_names_recordings_no_app_has_learned(run_cli, tmp_path: Path) -> None:
    """A recording left in an app's folder (cut short or not learned) is listed with how to
    learn it."""
    lib = tmp_path / "lib"
    _teach(run_cli, lib)
    episode = next((lib / "mt" / "episodes").glob("*.jsonl"))
    lost = lib / "lost" / "episodes" / "20261201T000000000.jsonl.partial"
    lost.parent.mkdir(parents=True)
    lost.write_bytes(episode.read_bytes())
    done = run_cli("apps", "list", "--library", str(lib))
    assert done.returncode == 0, done.stderr
    assert ("lost: 1 recording(s) not learned into the app "
            "(episodes/20261201T000000000.jsonl.partial): episodic learn lost") in done.stdout
    assert "mt:" not in done.stdout
