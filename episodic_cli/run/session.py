"""A live cell and what can be done with it: teach, learn, run, answer exceptions.

The TUI and the headless commands both drive this object; neither holds logic of its own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from episodic_cli.learn.recorder import Recorder, element_infos, new_episode_id
from episodic_cli.model.asm import Asm
from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import IN_MOTION, Role, robot_of
from episodic_cli.run.executor import EXCEPTION, RUNNING, ExceptionInfo, Executor
from episodic_cli.run.executor_rules import DRIVING, INIT

if TYPE_CHECKING:
    from episodic_cli.cell.port import LeadThroughPort, SessionPort
    from episodic_cli.learn.episode import Episode
    from episodic_cli.learn.tutor_script import TutorScript
    from episodic_cli.sim.world import World

# The learner and the tutor are imported where a fix or a lesson needs them: a run that stops
# on nothing (most headless runs, each a whole process) uses neither.


class Session:
    """A cell (its port) and its lead-through, with the recorder and executor on them.

    ``Session(cell, kinds)`` simulates the cell in process (a pymunk World); a session on
    another port (a served cell: remote/session.py) is made by ``_attach`` instead."""

    world: SessionPort
    lead: LeadThroughPort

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

        world = World(cell, kinds, seed=seed)
        robot = robot or robot_of(cell, kinds)
        self._attach(world, LeadThrough(world, robot=robot), cell, kinds, seed, robot, pose_every)
        self._sim = world

    def _attach(self, world: SessionPort, lead: LeadThroughPort, cell: Cell,
                kinds: Mapping[str, ElementKind], seed: int, robot: str,
                pose_every: int) -> None:
        """What every session holds, whatever port its cell is behind."""
        self.cell = cell
        self.kinds = kinds
        self.seed = seed
        self.world = world
        self.robot = robot
        self.lead = lead
        self.infos = element_infos(self.world, kinds, cell)
        self.roles = {n: i.role for n, i in self.infos.items()}
        self.pose_every = pose_every
        self.recorder: Recorder | None = None
        self.executor: Executor | None = None
        self._tick_hooks: list[Callable[[], None]] = []
        self._fixing: Executor | None = None  # the stopped run while a fix is shown
        self._sim: World | None = None  # the world, when it is simulated in this process

    # ---- the clock
    def step(self, n: int = 1) -> None:
        left = n
        while left > 0:
            left -= self._step_stretch(left)

    def _step_stretch(self, limit: int) -> int:
        """Step through the calm stretch ahead (at most ``limit`` ticks) at once, or else one
        tick that the executor, the recorder and the hooks all see; the ticks stepped."""
        if self.recorder is None and not self._tick_hooks:
            calm = self._calm(limit)
            if calm > 0:
                self.world.step(calm)
                return calm
        self.world.step()
        if self.recorder is not None:
            self.recorder.on_tick()
        ex = self.executor
        if ex is not None:
            ex.tick()
        for hook in self._tick_hooks:
            hook()
        return 1

    def _calm(self, limit: int) -> int:
        return calm_ticks(self.world, self.executor, limit)

    @property
    def time(self) -> float:
        return self.world.tick * self.world.dt

    # ---- teaching
    def start_recording(
        self, path: Path, fix: Mapping[str, str | None] | None = None,
        episode_id: str | None = None,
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
        for _ in range(round(max_s / self.world.dt)):
            if not any(e.state in IN_MOTION for e in self.world.elements.values()):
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
        from episodic_cli.learn.tutor import Tutor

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
        batches: int | None = 1,
    ) -> Executor:
        self.executor = Executor(
            asm, self.world, allowed_extra, speed=speed, roles=self.roles, parts_goal=parts,
            batches=batches,
        )
        return self.executor

    def refill(self) -> str | None:
        """Between batches the operator, by hand, takes the sorted parts away (what is in
        each outfeed is counted as the run's) and brings the trigger back (a full infeed
        tray). The refusal, if any."""
        ex = self.executor
        assert ex is not None
        contents = self.world.container_contents()
        for name, counts in sorted(contents.items()):
            if (name in ex.trigger_elements or self.roles.get(name) != Role.CONTAINER
                    or not sum(counts.values())
                    or not self.lead.is_hand_action(name, "unload")):
                continue
            if self.lead.operator(name, "unload") is None:
                carried = ex.stats.carried.setdefault(name, {})
                for res, n in counts.items():
                    carried[res] = carried.get(res, 0) + n
        for lit in ex.asm.trigger.sorted():
            el = self.world.elements.get(lit.element)
            if el is None or lit.negated or el.state == lit.state:
                continue
            acts = [t.command for t in el.machine.transitions
                    if t.dst == lit.state and t.command and self.lead.is_hand_action(
                        lit.element, t.command)]
            if not acts:
                return f"{lit.element} cannot be made {lit.state} by hand"
            refusal = self.lead.operator(lit.element, acts[0])
            if refusal:
                return refusal
        return None

    def run_until_settled(self, max_sim_time: float) -> str:
        """Step until the run completes, stops in an exception, or the sim time runs out."""
        ex = self.executor
        assert ex is not None
        world = self.world
        end = world.tick + round(max_sim_time / world.dt)
        if self._sim is not None and self.recorder is None and not self._tick_hooks:
            return self._run_unwatched(self._sim, ex, end)
        while world.tick < end and ex.driving:
            if ex.waiting_for_trigger:
                break  # back in Init after a batch: the operator's turn
            self._step_stretch(end - world.tick)
        return ex.status

    def _run_unwatched(self, world: World, ex: Executor, end: int) -> str:
        """`run_until_settled` in process with no recorder or hook to see the ticks: the
        steps of `_step_stretch` in one loop, and one skip more. While a door moves or a
        gripper closes, a bridge is due every tick, so no tick is calm, yet only the
        element's event can make the executor act (`Executor.idle_until_event`): the world
        steps to the tick that tells one, at most to the executor's deadline. The run is the
        same, tick for tick (tests/test_run_event_wait.py); the executor's own cost is what
        bench/executor_overhead.py measures."""
        step, quiet, look = world.step, world.quiet_ticks, ex.tick
        while world.tick < end and ex.status in DRIVING:
            if ex.status == INIT and ex.waiting_for_trigger:
                break  # back in Init after a batch: the operator's turn
            if ex.idle_until_event():
                # a door opening or a gripper closing: the world is busy every tick, the
                # executor only once its event comes, or at its deadline
                stop = min(end, ex.deadline_tick)
                if world.tick < stop:
                    told = world.events
                    step(stop - world.tick, True)
                    if world.events != told:
                        look()  # at the tick the event came, as tick by tick
                    continue
            if quiet() > 0:
                calm = calm_ticks(world, ex, end - world.tick)
                if calm > 0:
                    step(calm)
                    continue
            step()
            look()
        return ex.status

    def fix_header(self, info: ExceptionInfo) -> dict[str, str | None]:
        return {
            "asm_state": info.asm_state,
            "element": info.element,
            "state": info.state,
            "reason": info.reason,
            "kind": info.kind,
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
        # the episode's id is its file name, as for a demonstration
        self.start_recording(fix_path, fix=self.fix_header(ex.exception),
                             episode_id=fix_path.name.removesuffix(".jsonl"))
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
        from episodic_cli.learn.episode import read_episode
        from episodic_cli.learn.learner import learn

        path = self.end_fix()
        ex = self.executor
        assert ex is not None
        fix = read_episode(path)
        asm = learn([*(read_episode(p) for p in episodes), fix])
        sid = resume_state(asm, fix)
        if sid is None:
            # Hand actions and robot steps alike are steps of a fix; none means it showed
            # nothing the run could take up: the run resumes the step it stopped in.
            raise FixRefused("the fix changed nothing the run can take up: show what to do "
                             "(hand actions, element commands or robot motions)", path)
        reason = unattached(asm, fix)
        if reason is not None:
            raise FixRefused(reason, path)
        ex.replace_asm(asm)
        ex.resume_here(sid, done=True)
        return asm, path


def calm_ticks(world: SessionPort, ex: Executor | None, limit: int) -> int:
    """How many of the next ticks (at most `limit`) change nothing the executor looks at
    and find it with nothing to do: no bridge is due on them (World.quiet_ticks), it would
    not act on an unchanged cell, and its timeout is not due. Those are stepped at once;
    the run is the same as tick by tick (a served cell's stand-in steps the same way)."""
    calm = min(world.quiet_ticks(), limit)
    if calm <= 0 or ex is None or not ex.driving:
        return calm
    if ex.may_act_unchanged():
        return 0
    if ex.status == RUNNING:
        calm = min(calm, ex.deadline_tick - world.tick)
    return calm


class FixRefused(Exception):
    """A learned fix the ASM cannot use: nothing was learned into the app; says why."""

    def __init__(self, reason: str, episode: Path) -> None:
        super().__init__(reason)
        self.reason = reason
        self.episode = episode


def _state_of_step(asm: Asm, fix_episode: Episode, index: int) -> str | None:
    from episodic_cli.learn.learner import chain_of

    steps, _ = chain_of(fix_episode)
    if not steps:
        return None
    prov = steps[index].provenance
    return next((s.id for s in asm.states if prov in s.provenance), None)


def resume_state(asm: Asm, fix_episode: Episode) -> str | None:
    """Where the run picks up after a fix: the ASM state the fix's last step became (None:
    the fix has no step)."""
    return _state_of_step(asm, fix_episode, -1)


def unattached(asm: Asm, fix_episode: Episode) -> str | None:
    """Why the fix can never run (its first step has no way in), or None when it can."""
    first = _state_of_step(asm, fix_episode, 0)
    if first is None:
        return "the fix has no step"
    if any(t.src != first for t in asm.predecessors(first)):
        return None
    fix = fix_episode.fix or {}
    where = fix.get("asm_state", "?")
    if fix.get("kind") == "command":
        return (f"the fix cannot be attached: {where} was refused and no single step leads "
                f"into it, so nothing tells where to take the fix instead")
    return (f"the fix cannot be attached at {where}: its first step clashes with what the "
            f"ASM already does there and no element state tells them apart")


def new_id() -> str:
    return new_episode_id()
