"""The apps library: a folder of learned apps, `<root>/<app>/app.yaml` plus `<app>/episodes/`.

Every write is atomic (store.atomic), and each operation starts by sweeping the temp files that
a killed writer left behind, so a kill at any moment leaves the old app or the new one. An app
is validated before it is written: the library never holds a file it could not read back.
"""

from __future__ import annotations

import builtins
import contextlib
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from episodic_cli.store.app_file import (
    APP_NAME,
    MAX_APP_NAME,
    App,
    app_to_yaml,
    load_app,
    load_app_text,
)
from episodic_cli.store.atomic import atomic_write_bytes, sweep_temp_files
from episodic_cli.store.bounded import ReadRefused, read_limited
from episodic_cli.store.revisions import History, Revision, RevisionError
from episodic_cli.store.yamlio import FileError, FileErrors

ENV = "EPISODIC_LIBRARY"
DEFAULT = "apps_library"
APP_FILE = "app.yaml"
EPISODES = "episodes"


class LibraryError(Exception):
    """A library operation that cannot be done: an unknown or badly named app, a missing file."""


def resolve_root(
    option: str | os.PathLike[str] | None = None, env: Mapping[str, str] | None = None
) -> Path:
    """The library folder: `--library DIR`, else $EPISODIC_LIBRARY, else ./apps_library.

    A relative folder stays relative, so that messages show paths as the user typed them.
    """
    environ = os.environ if env is None else env
    if option is not None and str(option) != "":
        return Path(option).expanduser()
    return Path(environ.get(ENV) or DEFAULT).expanduser()


def check_name(name: str) -> str:
    """Return the app name, or raise LibraryError saying what a name may hold.

    A name is a folder of the library: checked before any file is read or written, so that no
    name reaches the disk that the file system would refuse (too long) or that means a path.
    """
    if not name:
        raise LibraryError("an app name cannot be empty")
    if len(name) > MAX_APP_NAME:
        raise LibraryError(
            f"bad app name {name[:20]!r}...: at most {MAX_APP_NAME} characters, got {len(name)}"
        )
    if not APP_NAME.fullmatch(name):
        raise LibraryError(
            f"bad app name {name!r}: use lowercase letters, digits, _ and -, starting with a letter"
        )
    return name


@dataclass(frozen=True)
class AppSummary:
    """One entry of `Library.list()`: the app, or why it cannot be read (never both)."""

    name: str
    path: Path
    app: App | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.app is not None


@dataclass(frozen=True)
class SavedRevision:
    """What a save did: the app, its new revision, and the file it is in."""

    app: str
    revision: Revision
    path: Path

    def line(self) -> str:
        """The one line the CLI and the run screen print after a save."""
        current = "" if self.revision.current else " (not current)"
        return (f"saved {self.app} r{self.revision.rev}{current} to {self.path}: "
                f"{self.revision.what}")


class Library:
    """The apps under one root folder."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        self._texts: dict[str, tuple[App, str]] = {}  # the file each loaded app was read from

    def __repr__(self) -> str:
        return f"Library({str(self.root)!r})"

    # ------------------------------------------------------------------------- paths

    def app_dir(self, name: str) -> Path:
        return self.root / check_name(name)

    def app_path(self, name: str) -> Path:
        return self.app_dir(name) / APP_FILE

    def episode_path(self, name: str, episode_id: str) -> Path:
        """Where an episode of an app is stored (`<app>/episodes/<id>.jsonl`)."""
        if not episode_id or os.sep in episode_id or "/" in episode_id or episode_id[0] == ".":
            raise LibraryError(f"bad episode id {episode_id!r}")
        return self.app_dir(name) / EPISODES / f"{episode_id}.jsonl"

    def cell_ref(self, cell_path: str | os.PathLike[str]) -> str:
        """How an app records its cell file: relative to the library's parent when inside it."""
        path = Path(os.path.abspath(cell_path))
        base = Path(os.path.abspath(self.root)).parent
        try:
            return path.relative_to(base).as_posix()
        except ValueError:
            return path.as_posix()

    def cell_path(self, app: App) -> Path:
        """The cell file an app was taught in, as a path one can open."""
        path = Path(app.cell_file)
        return path if path.is_absolute() else Path(os.path.abspath(self.root)).parent / path

    # ------------------------------------------------------------------------- reading

    def names(self) -> list[str]:
        """The folders that hold an app file, sorted (valid names or not)."""
        self.sweep()
        if not self.exists():
            return []
        return sorted(
            d.name
            for d in self.root.iterdir()
            if not d.name.startswith(".") and (d / APP_FILE).is_file()
        )

    def list(self) -> builtins.list[AppSummary]:
        """Every app, sorted by name; a damaged one comes with its error instead of the app."""
        out = []
        for name in self.names():
            path = self.root / name / APP_FILE
            try:
                out.append(AppSummary(name, path, app=self._load(name)))
            except (LibraryError, FileError, FileErrors) as err:
                out.append(AppSummary(name, path, error=str(err)))
        return out

    def load(self, name: str) -> App:
        """Load one app; LibraryError if there is none, FileErrors if it is damaged or newer."""
        self.sweep()
        return self._load(name)

    def _load(self, name: str) -> App:
        path = self.app_path(name)
        if not self.exists():
            raise LibraryError(self.missing())
        if (path.parent / "revisions").is_dir():
            with contextlib.suppress(OSError):  # a read-only library still loads
                History(path.parent).repair()  # a save killed after its commit point
        if not path.is_file():
            known = ", ".join(self.names()) or "none"
            raise LibraryError(f"no app {name!r} in {self.root} (apps: {known})")
        app = load_app(path)
        with contextlib.suppress(OSError, UnicodeError):
            self._texts[name] = (app, path.read_text(encoding="utf-8"))
        if app.name != name:
            raise LibraryError(
                f"{path}: the app in folder {name!r} is named {app.name!r}; "
                "rename the folder or the app"
            )
        return app

    def exists(self) -> bool:
        """Whether the library folder is there (a path the system refuses is not)."""
        try:
            return self.root.is_dir()
        except OSError:  # a name too long, say: pathlib only hides "not found"
            return False

    def missing(self) -> str:
        """The message for a library folder that is not there."""
        try:
            what = "is not a folder" if self.root.exists() else "does not exist"
        except OSError as err:
            what = f"cannot be read ({err.strerror or err})"
        return (
            f"no apps library at {self.root}: it {what} (choose one with --library DIR or "
            f"${ENV})"
        )

    def file_text(self, app: App) -> str | None:
        """The text of the file `app` was loaded from by this library (None: another app
        object): what `app_to_yaml(app)` gives, without the cost of writing it again."""
        entry = self._texts.get(app.name)
        return entry[1] if entry is not None and entry[0] is app else None

    # ------------------------------------------------------------------------- writing

    def check_writable(self, app: str | None = None) -> None:
        """Raise LibraryError unless ``app`` (or any app) can be saved here; leaves no file.

        The folders may not exist yet (the first save makes them), but the folder the library
        goes in must. Called before a command that saves does any work, so that a tutor never
        teaches a task for nothing.
        """
        root = self.root
        chain = [root] if app is None else [root, self.app_dir(app), self.app_dir(app) / EPISODES]
        try:
            deepest = None
            for folder in chain:
                if not folder.exists():
                    break
                if not folder.is_dir():
                    raise LibraryError(
                        f"the apps library {root} is not a folder" if folder == root
                        else f"cannot save app {app!r}: {folder} is in the way (not a folder)"
                    )
                deepest = folder
            if deepest is not None:
                probe = deepest / f".write-check.{os.urandom(4).hex()}.tmp"  # a sweepable name
                os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
                os.unlink(probe)
            elif not root.parent.is_dir():
                raise LibraryError(
                    f"the apps library {root} does not exist, nor does the folder {root.parent} "
                    "it would be made in"
                )
            elif not os.access(root.parent, os.W_OK | os.X_OK):
                raise LibraryError(
                    f"the apps library {root} does not exist and cannot be made: {root.parent} "
                    "is not writable"
                )
        except OSError as err:
            raise LibraryError(
                f"cannot write to the apps library {root}: {err.strerror or err}"
            ) from None

    def save(self, app: App, *, who: str | None = None, what: str | None = None,
             make_current: bool = True) -> Path:
        """Save an app as a new revision (`save_revision`); returns the file it is in:
        `<app>/app.yaml` when it is made current, else its revision file."""
        return self.save_revision(app, who=who, what=what, make_current=make_current).path

    def save_revision(self, app: App, *, who: str | None = None, what: str | None = None,
                      make_current: bool = True) -> SavedRevision:
        """Write an app as its next revision, atomically (creating `<app>/episodes/`).

        `who` made the change (default: the user), `what` it was (default "save");
        `make_current=False` keeps it beside the current one until it is chosen (`revert`)."""
        self.sweep()
        path = self.app_path(app.name)
        text = app_to_yaml(app)
        # Refuse to write what we could not read back: a bug upstream must not damage the library.
        try:
            again = app_to_yaml(load_app_text(text, str(path)))
        except FileErrors as err:
            raise ValueError(
                f"refusing to save app {app.name!r}, it would not load:\n{err}"
            ) from None
        if again != text:
            raise ValueError(f"refusing to save app {app.name!r}: its file does not read back")
        try:
            (path.parent / EPISODES).mkdir(parents=True, exist_ok=True)
            rev = History(path.parent).add(text.encode("utf-8"), who, what, make_current,
                                           before_when=_updated(path))
        except OSError as err:
            raise LibraryError(
                f"cannot save app {app.name!r} to {path}: {err.strerror or err}"
            ) from None
        except RevisionError as err:
            raise LibraryError(f"cannot save app {app.name!r}: {err}") from None
        where = path if rev.current else path.parent / rev.file
        return SavedRevision(app.name, rev, where)

    # ------------------------------------------------------------------------- history

    def history(self, name: str) -> builtins.list[Revision]:
        """An app's revisions, oldest first (one, for an app saved before they were kept)."""
        app = self.load(name)
        try:
            return History(self.app_dir(name)).revisions(fallback_when=app.updated)
        except RevisionError as err:
            raise LibraryError(str(err)) from None

    def load_revision(self, name: str, rev: int) -> App:
        """One revision of an app, current or not."""
        self.load(name)  # the app exists (and a killed save is rolled forward)
        hist = History(self.app_dir(name))
        try:
            entry = hist.get(rev)
            path = self.app_dir(name) / entry.file
            app = load_app_text(path.read_text(encoding="utf-8"), str(path))
        except RevisionError as err:
            raise LibraryError(str(err)) from None
        except OSError as err:
            raise LibraryError(f"cannot read revision {rev} of {name!r}: "
                               f"{err.strerror or err}") from None
        return app

    def revert(self, name: str, rev: int, *, who: str | None = None,
               what: str | None = None) -> SavedRevision:
        """Make revision `rev` the app again, as a new revision (nothing is lost: the one it
        replaces stays in the history)."""
        app = self.load_revision(name, rev)
        return self.save_revision(app, who=who, what=what or f"revert to r{rev}")

    def add_episode(self, name: str, src: str | os.PathLike[str]) -> str:
        """Copy an episode file into the app (atomically); returns `episodes/<file name>`."""
        self.sweep()
        source = Path(src)
        if source.suffix != ".jsonl":
            raise LibraryError(f"{source}: an episode file ends in .jsonl")
        dest = self.episode_path(name, source.stem)
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            if source.resolve() != dest.resolve():
                _copy_atomic(source, dest)
        except OSError as err:
            raise LibraryError(
                f"cannot copy {source} to {dest}: {err.strerror or err}"
            ) from None
        return f"{EPISODES}/{dest.name}"

    def sweep(self, older_than: float = 60.0) -> int:
        """Remove temp files left by killed writers; returns how many were removed. A
        recording cut short (`<id>.jsonl.partial`) is not one: it stays, to be recovered
        (store.recordings)."""
        if not self.exists():
            return 0
        return sweep_temp_files(self.root, older_than)


def _updated(path: Path) -> str:
    """When the app file at `path` says it was last updated ("" if it cannot tell)."""
    try:
        return load_app(path, keep=False).updated  # replaced next: no cache file for it
    except (OSError, FileError, FileErrors):
        return ""


def _copy_atomic(source: Path, dest: Path) -> None:
    # Episodes are a few MB at most: reading one whole keeps the copy a single atomic write.
    # Read with the episode reader's limit, never blocking: a FIFO or a device is refused.
    try:
        from episodic_cli.learn.episode import MAX_EPISODE_BYTES  # its checks cost a run

        data = read_limited(source, MAX_EPISODE_BYTES)
    except ReadRefused as err:
        raise LibraryError(f"{source}: {err}") from None
    atomic_write_bytes(dest, data)
