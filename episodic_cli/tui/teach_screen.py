"""The teach screen: lead the robot by keys, record demonstrations, learn them, save the app.

Recording, learning and saving go through the same functions as `episodic teach --headless`
(`Session.start_recording`/`stop_recording`, `run.teaching.learn_checked`, `Library.save`).
Learning runs in a worker thread: it reads episode files only, never the live world, and
replays the new app in a sim of its own to check it. An app that does not reproduce the
demonstration is saved only after a confirmation; quitting with work unsaved asks first.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from textual import work
from textual.binding import Binding, BindingType
from textual.widgets import Static

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.run.teaching import Checked, existing, learn_checked
from episodic_cli.store.app_file import App as LearnedApp
from episodic_cli.store.library import LibraryError
from episodic_cli.tui.choice import Choice
from episodic_cli.tui.screen_base import COMMON_BINDINGS, LEAD_BINDINGS, CellScreen
from episodic_cli.tui.script_player import ScriptPlayer

if TYPE_CHECKING:
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.run.session import Session
    from episodic_cli.store.library import Library


class TeachScreen(CellScreen):
    # Its own keys first: a narrow footer keeps these (and help, quit) and cuts the jog keys.
    BINDINGS: list[BindingType] = [
        Binding("s", "save", "save", priority=True, tooltip="save the learned app"),
        Binding("r", "record", "record", priority=True,
                tooltip="start a recording of a demonstration, or end it"),
        Binding("l", "learn", "learn", priority=True,
                tooltip="learn the app from the recordings, and check it"),
        *COMMON_BINDINGS,
        *LEAD_BINDINGS,
    ]

    def __init__(
        self,
        session: Session,
        app_name: str,
        library: Library,
        *,
        script: TutorScript | None = None,
        autorun: bool = True,
        add: bool = False,
        replaces: str | None = None,
    ) -> None:
        super().__init__(session, autorun=autorun)
        self.app_name = app_name
        self.library = library
        self.teaching = script is None  # a tutor script has the robot until it ends
        self.player = ScriptPlayer(session, script) if script is not None else None
        self.episodes: list[str] = []  # this session's recordings, "episodes/<id>.jsonl"
        self.add = add  # learn from the app's episodes and this session's
        self.replaces = replaces  # what saving replaces, in words
        self.learned: LearnedApp | None = None
        self.checked: Checked | None = None
        self.learned_from: tuple[str, ...] = ()
        self.saved = False  # the learned app is the one in the library
        self.learning = False

    def started(self) -> None:
        self.clock.start()
        if self.player is not None:
            self.action_record()
            self.say("playing the tutor script (recording); it is learned when it ends")
            return
        if self.add:
            self.say(f"adding to {self.app_name}: r records, l learns from all its episodes")
            return
        if self.replaces:
            self.say(f"saving {self.replaces}; tab arm, arrows jog, space grip, r record")
            return
        self.say("lead the robot: tab arm, arrows jog, space grip, h home, z zoom, r record, "
                 "l learn, s save")

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action in ("record", "learn") and self.player is not None:
            return False  # the script's recording ends with the script
        return super().check_action(action, parameters)

    def advance(self, ticks: int) -> int:
        player = self.player
        if player is None:
            return super().advance(ticks)
        taken = player.run(ticks)
        if player.finished:
            self.player = None
            self._script_ended(player)
        return taken

    def _script_ended(self, player: ScriptPlayer) -> None:
        self.teaching = True
        if player.error is not None:
            self.session.stop_recording()  # not kept: a failed script is no demonstration
            self.say(f"the tutor script failed: {player.error}")
            return
        self._stop_recording()
        self.action_learn()

    def mode_text(self) -> str:
        if self.player is not None:
            return "teach · tutor script"
        if self.learning:
            return "teach · learning…"
        if self.learned is not None:
            state = "saved" if self.saved else "not saved"
            return f"teach · {len(self.learned.asm.states)} states learned ({state})"
        return "teach"

    # ---- recording
    def action_record(self) -> None:
        s = self.session
        if s.recorder is None:
            eid = new_episode_id()
            path = self.library.episode_path(self.app_name, eid)
            s.start_recording(path, episode_id=eid)
            self.say(f"recording {path.name} (r stops)")
            return
        rel = self._stop_recording()
        self.say(f"recorded {rel}: l learns, r records another demonstration")

    def _stop_recording(self) -> str:
        path = self.session.stop_recording()
        rel = path.relative_to(self.library.app_dir(self.app_name)).as_posix()
        self.episodes.append(rel)
        return rel

    # ---- learning and saving
    def all_episodes(self) -> list[str]:
        """What learning reads: this session's recordings, after the app's with --add."""
        base: list[str] = []
        if self.add:
            old = existing(self.library, self.app_name)
            base = list(old.episodes) if old is not None else []
        return [*base, *(e for e in self.episodes if e not in base)]

    def action_learn(self) -> None:
        if self.learning:
            return
        if self.session.recorder is not None:
            self._stop_recording()
        if not self.episodes:
            self.say("nothing recorded yet: r starts a recording")
            return
        self.learning = True
        episodes = self.all_episodes()
        self.say(f"learning from {len(episodes)} episode(s), then replaying it to check…")
        self._learn(episodes)

    def _check(self, episodes: list[str]) -> Checked:
        s = self.session
        previous = existing(self.library, self.app_name) if self.add else self.learned
        return learn_checked(self.library, self.app_name, s.cell, s.kinds, s.infos, episodes,
                             previous=previous)

    @work(thread=True, exclusive=True, group="learn")
    def _learn(self, episodes: list[str]) -> None:
        try:
            checked = self._check(episodes)
        except Exception as exc:  # noqa: BLE001 - a bad recording is a message, not a crash
            self.app.call_from_thread(self._learn_failed, f"{type(exc).__name__}: {exc}")
            return
        self.app.call_from_thread(self._learned, checked, tuple(episodes))

    def _learned(self, checked: Checked, episodes: tuple[str, ...]) -> None:
        self.learning = False
        self.checked, self.learned, self.learned_from = checked, checked.app, episodes
        self.saved = False
        self.tree.show(checked.app.asm)
        findings = checked.findings()
        detail = self.query_one("#detail", Static)
        detail.update("\n".join(findings) if findings else "")
        if checked.ok:
            self.say(f"{checked.summary()}: s saves {self.app_name}")
        else:
            first = findings[0] if findings else ""
            self.say(f"{checked.summary()} — {first} (s asks before saving)")

    def _learn_failed(self, message: str) -> None:
        self.learning = False
        self.say(f"learning failed: {message}")

    def action_save(self) -> None:
        if self.learned is None or self.checked is None:
            self.say("nothing learned yet: l learns the recorded episodes")
            return
        if self.checked.ok:
            self._save()
            return
        question = (f"{self.checked.summary()}.\n\n" + "\n".join(self.checked.findings()[:4])
                    + "\n\nSave it anyway? (the recordings stay either way)")

        def answered(choice: str | None) -> None:
            if choice == "y":
                self._save()
            else:
                self.say("not saved: show the task again (r), or s and y to save it as it is")

        self.app.push_screen(Choice(question, [("y", "save anyway"), ("n", "don't save")]),
                             answered)

    def _save(self) -> bool:
        assert self.learned is not None
        try:
            n = len(self.learned.episodes)
            saved = self.library.save_revision(self.learned,
                                               what=f"teach: learned from {n} episode(s)")
        except (OSError, ValueError, LibraryError) as exc:  # the library validates first
            self.say(f"not saved: {str(exc).splitlines()[-1]}")
            return False
        self.saved = True
        note = f" ({self.replaces})" if self.replaces and not self.add else ""
        self.say(f"{saved.line()}{note}")
        return True

    # ---- quitting
    def unsaved(self) -> str | None:
        """What quitting now would leave unsaved, in words (None: nothing)."""
        if self.player is not None:
            return None  # a script is replayable: nothing of the person's is at stake
        if self.session.recorder is not None:
            return "A demonstration is being recorded"
        if self.episodes and (self.learned is None or self.learned_from != tuple(
                self.all_episodes())):
            return "Your recordings are not learned yet"
        if self.learned is not None and not self.saved:
            return "The learned app is not saved"
        return None

    def keep_work(self) -> str:
        """Quit, saving: the recording ends, is learned and saved if it checks out; the
        recordings stay in the library whatever happens. Returns what to print on exit."""
        if self.session.recorder is not None:
            self._stop_recording()
        episodes = self.all_episodes()
        if self.learned is None or self.learned_from != tuple(episodes):
            self.checked = self._check(episodes)
            self.learned, self.learned_from = self.checked.app, tuple(episodes)
        assert self.checked is not None
        if self.checked.ok and self._save():
            return f"saved {self.library.app_path(self.app_name)}: {self.checked.summary()}"
        cell = self.session.cell.path
        return (f"{self.checked.summary()}: NOT saved. The recordings are kept in "
                f"{self.library.app_dir(self.app_name)}: episodic learn {self.app_name} "
                f"{' '.join(episodes)} --cell {cell} [--force]")

    def drop_work(self) -> None:
        """Quit, discarding what this session recorded and did not save."""
        s = self.session
        if s.recorder is not None:
            s.recorder.abandon()
            s.recorder = None
        kept = set(self.learned.episodes) if self.learned is not None and self.saved else set()
        for rel in self.episodes:
            if rel not in kept:
                (self.library.app_dir(self.app_name) / rel).unlink(missing_ok=True)
        self.episodes = []

    def on_unmount(self) -> None:
        # However the screen ends (a closed terminal too), a recording under way is kept as a
        # complete episode file, to be learned later (`episodic learn`).
        if self.session.recorder is not None:
            self._stop_recording()
