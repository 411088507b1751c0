"""The teach screen: lead the robot by keys, record demonstrations, learn them, save the app.

Recording, learning and saving go through the same functions as `episodic teach --headless`
(`Session.start_recording`/`stop_recording`, `run.apps.app_from_episodes`, `Library.save`).
Learning runs in a worker thread: it reads episode files only, never the live world.
"""

from __future__ import annotations

from typing import Any

from textual import work
from textual.binding import Binding, BindingType

from episodic_cli.learn.recorder import new_episode_id
from episodic_cli.store.app_file import App as LearnedApp
from episodic_cli.store.library import LibraryError
from episodic_cli.tui.screen_base import LEAD_BINDINGS, CellScreen
from episodic_cli.tui.script_player import ScriptPlayer


class TeachScreen(CellScreen):
    BINDINGS: list[BindingType] = [
        *LEAD_BINDINGS,
        Binding("r", "record", "record", priority=True),
        Binding("l", "learn", "learn", priority=True),
        Binding("s", "save", "save", priority=True),
    ]

    def __init__(
        self,
        session: Any,
        app_name: str,
        library: Any,
        *,
        script: Any = None,
        autorun: bool = True,
    ) -> None:
        super().__init__(session, autorun=autorun)
        self.app_name = app_name
        self.library = library
        self.teaching = script is None  # a tutor script has the robot until it ends
        self.player = ScriptPlayer(session, script) if script is not None else None
        self.episodes: list[str] = []  # this session's recordings, "episodes/<id>.jsonl"
        self.learned: LearnedApp | None = None
        self.learning = False

    def started(self) -> None:
        self.clock.start()
        if self.player is not None:
            self.action_record()
            self.say("playing the tutor script (recording); it is learned when it ends")
            return
        self.say("lead the robot: tab arm, arrows jog, space grip, r record, l learn, s save")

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
            return f"teach · {len(self.learned.asm.states)} states learned"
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
    def action_learn(self) -> None:
        if self.learning:
            return
        if self.session.recorder is not None:
            self._stop_recording()
        if not self.episodes:
            self.say("nothing recorded yet: r starts a recording")
            return
        self.learning = True
        self.say(f"learning from {len(self.episodes)} episode(s)…")
        self._learn(list(self.episodes))

    @work(thread=True, exclusive=True, group="learn")
    def _learn(self, episodes: list[str]) -> None:
        from episodic_cli.run.apps import app_from_episodes

        s = self.session
        try:
            app = app_from_episodes(self.library, self.app_name, s.cell, s.infos, episodes,
                                    previous=self.learned)
        except Exception as exc:  # noqa: BLE001 - a bad recording is a message, not a crash
            self.app.call_from_thread(self._learn_failed, f"{type(exc).__name__}: {exc}")
            return
        self.app.call_from_thread(self._learned, app)

    def _learned(self, app: LearnedApp) -> None:
        self.learning = False
        self.learned = app
        self.tree.show(app.asm)
        self.say(f"learned {len(app.asm.states)} states: s saves {self.app_name}")

    def _learn_failed(self, message: str) -> None:
        self.learning = False
        self.say(f"learning failed: {message}")

    def action_save(self) -> None:
        if self.learned is None:
            self.say("nothing learned yet: l learns the recorded episodes")
            return
        try:
            path = self.library.save(self.learned)
        except (OSError, ValueError, LibraryError) as exc:  # the library validates before writing
            self.say(f"not saved: {str(exc).splitlines()[-1]}")
            return
        self.say(f"saved {path}")

    def on_unmount(self) -> None:
        # Quitting mid-recording keeps what was recorded as a complete episode file.
        if self.session.recorder is not None:
            self._stop_recording()
