"""Teaching and learning into the library, checked before anything is saved.

Learning checks itself (docs/learning.md): the new app is replayed against its own
demonstrations in the sim and every episode, fixes too, is traced through it
(`run.verify.verify_app`). An app that does not reproduce what the tutor showed is not saved
unless the user says so (`force`: `--force` on the command line, a confirmation on the teach
screen); the recording is kept either way, so it can be learned again later.

The teach screen, `episodic teach --headless` and `episodic learn` all go through here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.learn.tutor_script import TutorScript
from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.run.library_ops import _now, app_from_episodes
from episodic_cli.run.verify import Verdict, verify_app
from episodic_cli.store.app_file import App
from episodic_cli.store.library import Library, LibraryError

if TYPE_CHECKING:
    from episodic_cli.learn.episode import ElementInfo
    from episodic_cli.run.session import Session


@dataclass(frozen=True)
class Checked:
    """A learned app and what replaying it against its episodes showed."""

    app: App
    verdicts: tuple[Verdict, ...]

    @property
    def ok(self) -> bool:
        return bool(self.app.asm.states) and all(v.ok for v in self.verdicts)

    def summary(self) -> str:
        n = len(self.app.asm.states)
        if not n:
            return "nothing learned: the recording changed nothing in the cell"
        shown = sum(1 for v in self.verdicts)
        if self.ok:
            return f"learned {n} states; it reproduces what you showed ({shown} episode(s))"
        bad = sum(1 for v in self.verdicts if not v.ok)
        return f"learned {n} states; it does NOT reproduce {bad} of {shown} episode(s)"

    def findings(self) -> list[str]:
        """Each problem, with what to do about it."""
        out: list[str] = []
        for v in self.verdicts:
            if v.ok:
                continue
            for d in v.differences:
                out.append(f"{v.episode}: {d}")
            if v.advice:
                out.append(f"  → {v.advice}")
        return out


class NotSaved(Exception):
    """A learned app that did not pass its check, kept out of the library."""

    def __init__(self, checked: Checked, recordings: Sequence[str]) -> None:
        super().__init__(checked.summary())
        self.checked = checked
        self.recordings = tuple(recordings)


def learn_checked(
    library: Library,
    name: str,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    infos: Mapping[str, ElementInfo],
    episodes: Sequence[str],
    previous: App | None = None,
) -> Checked:
    """Learn `name` from its episodes (relative to its folder) and check the result."""
    app = app_from_episodes(library, name, cell, infos, list(episodes), previous=previous)
    paths = [library.app_dir(name) / e for e in episodes]
    verdicts = verify_app(app, paths, cell, kinds) if app.asm.states else []
    return Checked(app, tuple(verdicts))


def save_checked(library: Library, checked: Checked, force: bool = False,
                 what: str | None = None) -> Path:
    """Save a checked app as a new revision (`what` says why); NotSaved when it did not pass
    and `force` is not given."""
    if not checked.ok and not force:
        raise NotSaved(checked, checked.app.episodes)
    return library.save(checked.app, what=what)


def existing(library: Library, name: str) -> App | None:
    try:
        return library.load(name)
    except LibraryError:
        return None
    except Exception:  # noqa: BLE001 - a damaged app file is replaced like any other
        return None


def replacing(library: Library, name: str) -> str | None:
    """What saving `name` anew would replace, in words (None: nothing)."""
    old = existing(library, name)
    if old is None:
        return None
    return (f"replaces the app {name!r} ({len(old.asm.states)} states, "
            f"{len(old.episodes)} episode(s), updated {old.updated})")


def teach_on(
    session: Session,
    library: Library,
    name: str,
    cell: Cell,
    script: TutorScript,
    add: bool = False,
    force: bool = False,
) -> tuple[Checked, Path]:
    """Record the script as a new episode of `name`, learn (from it alone, or with `add` from
    the app's episodes and it), check, save; NotSaved when the check fails."""
    eid = new_episode_id()
    path = library.episode_path(name, eid)
    session.teach(script, path, episode_id=eid)
    rel = path.relative_to(library.app_dir(name)).as_posix()
    old = existing(library, name) if add else None
    episodes = [*old.episodes, rel] if old is not None else [rel]
    checked = learn_checked(library, name, cell, session.kinds, session.infos, episodes,
                            previous=old)
    what = f"teach: learned from {len(episodes)} episode(s)"
    return checked, save_checked(library, checked, force, what=what)


def relearn_checked(
    library: Library,
    name: str,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    infos: Mapping[str, ElementInfo],
    episodes: Sequence[str] | None = None,
    add: bool = False,
    force: bool = False,
) -> tuple[Checked, Path | None]:
    """`episodic learn`: learn `name` again from its episodes, from the given ones, or (with
    `add`) from its episodes and the given ones; the app is created when there is none yet.
    Returns the check and where it was saved (None: unchanged, nothing to write)."""
    old = existing(library, name)
    given = list(episodes or [])
    if old is None:
        if not given:
            raise LibraryError(f"no app {name!r} in {library.root}: name the episodes to learn "
                               "it from")
        eps = given
    elif add:
        eps = [*old.episodes, *(e for e in given if e not in old.episodes)]
    else:
        eps = given or list(old.episodes)
    checked = learn_checked(library, name, cell, kinds, infos, eps, previous=old)
    app = checked.app
    if old is not None:
        app = replace(old, asm=app.asm, episodes=app.episodes, elements=app.elements)
        if app == old:
            return Checked(old, checked.verdicts), None
        app = replace(app, updated=_now())
        checked = Checked(app, checked.verdicts)
    what = f"learn: from {len(eps)} episode(s)"
    return checked, save_checked(library, checked, force, what=what)
