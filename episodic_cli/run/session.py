"""A live cell and what can be done with it: teach, learn, run, answer exceptions.

The TUI and the headless commands both drive this object; neither holds logic of its own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from episodic_cli.learn.episode import read_episode
from episodic_cli.learn.learner import learn
from episodic_cli.learn.recorder import Recorder, element_infos, new_episode_id
from episodic_cli.learn.tutor import Tutor
from episodic_cli.learn.tutor_script import TutorScript
from episodic_cli.model.asm import Asm
from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.run.executor import EXCEPTION, INIT, RUNNING, ExceptionInfo, Executor


class Session:
    def __init__(
        self,
        cell: Cell,
        kinds: Mapping[str, ElementKind],
        seed: int = 0,
        robot: str | None = None,
        pose_every: int = 5,
    ) -> None:
        from episodic_cli.sim.leadthrough import LeadThrough
        from episodic_cli.sim.world import World

        self.cell = cell
        self.kinds = kinds
        self.seed = seed
        self.world = World(cell, kinds, seed=seed)
        self.robot = robot or next((e.name for e in cell.elements if e.kind == "yumi"), "yumi")
        self.lead = LeadThrough(self.world, robot=self.robot)
        self.infos = element_infos(self.world, kinds, cell)
        self.roles = {n: i.role for n, i in self.infos.items()}
        self.pose_every = pose_every
        self.recorder: Recorder | None = None
        self.executor: Executor | None = None
        self._tick_hooks: list[Callable[[], None]] = []
        self._fixing: Executor | None = None  # the stopped run while a fix is shown

    # ---- the clock
    def step(self, n: int = 1) -> None:
        world, rec = self.world, self.recorder
        left = n
        while left > 0:
            if rec is None and not self._tick_hooks:
                calm = self._calm(left)
                if calm > 0:
                    world.step(calm)
                    left -= calm
                    continue
            left -= 1
            world.step()
            if rec is not None:
                rec.on_tick()
            ex = self.executor
            if ex is not None:
                ex.tick()
            for hook in self._tick_hooks:
                hook()

    def _calm(self, limit: int) -> int:
        return calm_ticks(self.world, self.executor, limit)

    @property
    def time(self) -> float:
        return self.world.tick * self.world.dt

    # ---- teaching
    def start_recording(
        self, path: Path, fix: Mapping[str, Any] | None = None, episode_id: str | None = None
    ) -> Recorder:
        if self.recorder is not None:
            raise RuntimeError("already recording")
        rec = Recorder(
            self.world,
            path,
            self.infos,
            self.cell.name,
            episode_id,
            fix,
            pose_every=self.pose_every,
            seed=self.seed,
        )
        rec.start()
        self.recorder = rec
        return rec

    def settle(self, max_s: float = 2.0) -> None:
        """Step until no arm or gripper is still in motion (the last standstill is recorded)."""
        moving = ("moving", "closing", "opening")
        for _ in range(round(max_s / self.world.dt)):
            if not any(e.state in moving for e in self.world.elements.values()):
                return
            self.step()

    def stop_recording(self) -> Path:
        if self.recorder is None:
            raise RuntimeError("not recording")
        self.settle()
        rec, self.recorder = self.recorder, None
        return rec.stop()

    def play(self, script: TutorScript) -> None:
        """Do what the script says through the lead-through API (records if recording)."""
        Tutor(self.world, self.lead, self.step, robot=self.robot).run(script)

    def teach(self, script: TutorScript, path: Path, episode_id: str | None = None) -> Path:
        self.start_recording(path, episode_id=episode_id)
        try:
            self.play(script)
        except BaseException:
            if self.recorder is not None:
                self.recorder.abandon()
                self.recorder = None
            raise
        return self.stop_recording()

    # ---- running
    def start_run(
        self,
        asm: Asm,
        allowed_extra: Mapping[str, set[tuple[str, str]]] | None = None,
        parts: int | None = None,
        speed: float | None = None,
    ) -> Executor:
        self.executor = Executor(
            asm, self.world, allowed_extra, speed=speed, roles=self.roles, parts_goal=parts
        )
        return self.executor

    def run_until_settled(self, max_sim_time: float) -> str:
        """Step until the run completes, stops in an exception, or the sim time runs out."""
        ex = self.executor
        assert ex is not None
        end = self.world.tick + round(max_sim_time / self.world.dt)
        while self.world.tick < end and ex.status in ("init", RUNNING):
            quiet = self.recorder is None and not self._tick_hooks
            self.step(max(1, self._calm(end - self.world.tick)) if quiet else 1)
        return ex.status

    def fix_header(self, info: ExceptionInfo) -> dict[str, Any]:
        return {
            "asm_state": info.asm_state,
            "element": info.element,
            "state": info.state,
            "reason": info.reason,
        }

    def learn_fix(
        self,
        episodes: list[Path],
        demonstrate: Callable[[], None],
        fix_path: Path,
    ) -> tuple[Asm, Path]:
        """The operator's *learn*: record the tutor from here, relearn with it, resume.

        `demonstrate()` shows the fix (a tutor script); the TUI, whose keys arrive one by
        one, calls `begin_fix` and `finish_fix` itself."""
        self.begin_fix(fix_path)
        try:
            demonstrate()
        except BaseException:
            self.end_fix()
            raise
        return self.finish_fix(episodes)

    def begin_fix(self, fix_path: Path) -> None:
        """The tutor has the cell from here, recorded as a fix of the run's exception."""
        ex = self.executor
        assert ex is not None and ex.status == EXCEPTION and ex.exception is not None
        # the episode's id is its file's name: a fix is found by either
        self.start_recording(fix_path, fix=self.fix_header(ex.exception),
                             episode_id=fix_path.stem)
        self._fixing, self.executor = ex, None  # the executor waits while the fix is shown

    @property
    def fixing(self) -> bool:
        return self._fixing is not None

    def end_fix(self) -> Path:
        """Stop recording the fix (the episode file is whole); the run stays stopped."""
        saved, self._fixing = self._fixing, None
        assert saved is not None, "no fix is being shown"
        try:
            return self.stop_recording()
        finally:
            self.executor = saved

    def finish_fix(self, episodes: list[Path]) -> tuple[Asm, Path]:
        """Stop recording, relearn with the fix, resume where the fix ends: (ASM, fix path)."""
        path = self.end_fix()
        ex = self.executor
        assert ex is not None
        asm = learn([read_episode(p) for p in [*episodes, path]])
        ex.replace_asm(asm)
        ex.resume_here(resume_state(asm, read_episode(path)), done=True)
        return asm, path


def calm_ticks(world: Any, ex: Executor | None, limit: int) -> int:
    """How many of the next ticks (at most `limit`) change nothing the executor looks at
    and find it with nothing to do: no bridge is due on them (World.quiet_ticks), it would
    not act on an unchanged cell, and its timeout is not due. Those are stepped at once;
    the run is the same as tick by tick (a served cell's stand-in steps the same way)."""
    calm = min(world.quiet_ticks(), limit)
    if calm <= 0 or ex is None or ex.status not in (INIT, RUNNING):
        return calm
    if ex.may_act_unchanged():
        return 0
    if ex.status == RUNNING:
        calm = min(calm, ex.deadline_tick - world.tick)
    return calm


def resume_state(asm: Asm, fix_episode: Any) -> str:
    """Where the run picks up after a fix: the ASM state the fix's last step became."""
    from episodic_cli.learn.learner import chain_of

    steps, _ = chain_of(fix_episode)
    if steps:
        last = steps[-1].provenance
        for s in asm.states:
            if last in s.provenance:
                return s.id
    return asm.first or asm.states[0].id


def new_id() -> str:
    return new_episode_id()
