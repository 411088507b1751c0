"""What the teach and run screens share: the layout, the sim clock, the feeds, lead-through keys.

Everything here calls the session's public API (``session.step``, ``session.lead``,
``session.world`` for snapshots and event subscriptions); no cell logic lives in the screen.
The lead-through keys are bindings of this base class, enabled while ``teaching`` is true: the
teach screen always, the run screen while the tutor demonstrates a fix.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from textual.app import ComposeResult
from textual.binding import ActiveBinding, Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Static

from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.roles import CLOSED_EMPTY
from episodic_cli.sim.aim import aim, miss_reason
from episodic_cli.tui.asm_tree import AsmTree
from episodic_cli.tui.cell_view import CellView
from episodic_cli.tui.clock import SimClock, speed_text
from episodic_cli.tui.commands import PaletteEntry, valid_entries
from episodic_cli.tui.panels import ElementPanel, EventLog, StatusBar, command_line, event_line
from episodic_cli.tui.pick import clicked, element_detail
from episodic_cli.tui.readout import ToolReadout

if TYPE_CHECKING:
    from episodic_cli.run.session import Session

# How often the sim clock is pumped (each pump steps many ticks); the cell view draws once per
# pump, so every frame shows the world just stepped (a view timer of its own beat against the
# pump: frames 2, 2, then 4 ticks apart, and a late timer tick was a frame lost).
PUMP_S = 1 / 50

TEACH_ACTIONS = {"select_arm", "jog", "grip", "speed", "stop_all", "home"}

LEAD_BINDINGS: list[BindingType] = [
    Binding("tab", "select_arm", "arm", priority=True, tooltip="select the other arm"),
    Binding("left", "jog(-1, 0)", "jog", key_display="←↑↓→", priority=True,
            tooltip="jog the selected arm's tool point one step"),
    Binding("right", "jog(1, 0)", "jog", show=False, priority=True),
    Binding("up", "jog(0, 1)", "jog", show=False, priority=True),
    Binding("down", "jog(0, -1)", "jog", show=False, priority=True),
    Binding("space", "grip", "grip", priority=True,
            tooltip="close the selected gripper (on the part under it), or open it"),
    Binding("q", "jog(0, 0, 1)", "yaw", key_display="q/e", priority=True,
            tooltip="turn the tool (yaw) one step"),
    Binding("e", "jog(0, 0, -1)", "yaw", show=False, priority=True),
    Binding("1", "speed(1)", "speed", key_display="1/2/3", priority=True,
            tooltip="jog speed: 1 fine (1 mm a press), 2 (5 mm), 3 coarse (25 mm)"),
    Binding("2", "speed(2)", "speed", show=False, priority=True),
    Binding("3", "speed(3)", "speed", show=False, priority=True),
    Binding("h", "home", "home", priority=True, tooltip="send the selected arm home"),
    Binding("escape", "stop_all", "stop", priority=True, tooltip="stop all motion"),
    Binding("z", "zoom", "zoom", priority=True,
            tooltip="zoom ×4 around the tool, or back to the whole cell"),
]

# Every screen's last keys: help and quit stay in the footer however narrow (the screens list
# their own keys first, the footer cuts from the right).
COMMON_BINDINGS: list[BindingType] = [
    Binding("question_mark", "help", "help", key_display="?", priority=True,
            tooltip="this help: the keys and what they do now"),
    Binding("f1", "help", "help", show=False, priority=True),
    Binding("ctrl+q", "app.quit", "quit", priority=True,
            tooltip="quit (asks first when work is unsaved)"),
]


class CellScreen(Screen[None]):
    """The shared layout; subclasses add their keys and what the tree shows."""

    mode = "teach"
    # Classes for episodic.tcss: small terminals collapse panels (80×24 still works).
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (120, "-wide")]
    VERTICAL_BREAKPOINTS = [(0, "-short"), (36, "-tall")]

    def __init__(self, session: Session, *, autorun: bool = True) -> None:
        super().__init__()
        self.session = session
        self.autorun = autorun  # False in tests: they step the session themselves
        self.teaching = False
        self.clock = SimClock(self.advance, 1.0 / session.world.dt)
        self._halt = False  # set mid-chunk to stop stepping at once (a stop, a single step)
        self._lines: list[str] = []
        self._message = ""
        self._ready = False
        self._synced = -1  # the world revision the panels show (see pump)
        self._missed: list[str] = []  # grippers that closed on nothing since the last sync
        session.world.subscribe(self._on_event)
        session.world.subscribe_commands(self._on_command)

    # ---- layout
    def compose(self) -> ComposeResult:
        with Horizontal(id="main"):
            with Vertical(id="left"):
                # No timer of its own: the pump (or, without autorun, sync) draws it.
                yield CellView(self.session.world.snapshot, fps=None, id="cell")
                yield ToolReadout(id="readout")
            with Vertical(id="right"):
                yield AsmTree(id="tree")
                yield Static("", id="detail")
                yield ElementPanel(id="elements")
                yield EventLog(id="log")
        yield from self.compose_extra()
        yield StatusBar(id="status")
        yield Footer()

    def compose_extra(self) -> ComposeResult:
        yield from ()

    def on_mount(self) -> None:
        self._ready = True  # widgets exist from here on: sync() may touch them
        if self.autorun:
            self.set_interval(PUMP_S, self.pump)
        for wid, title in (("#cell", "cell"), ("#tree", "ASM"), ("#elements", "elements"),
                           ("#log", "events")):
            self.query_one(wid).border_title = title
        self.started()
        self.sync()

    def started(self) -> None:
        """Subclasses set themselves up here (Textual calls every class's on_mount)."""

    @property
    def cell_view(self) -> CellView:
        return self.query_one(CellView)

    @property
    def tree(self) -> AsmTree:
        return self.query_one(AsmTree)

    @property
    def status_bar(self) -> StatusBar:
        return self.query_one(StatusBar)

    @property
    def event_log(self) -> EventLog:
        return self.query_one(EventLog)

    # ---- the clock
    def pump(self) -> None:
        """What the timer calls: step the sim by the wall time elapsed, refresh the panels,
        then draw the cell view (it skips the frame when nothing it shows has changed).

        When the world did nothing meanwhile (same revision: the cell at rest, no event, no
        command) and no run is going, only the clock moved: the status bar shows it, and the
        panels, which would all come out the same, are left alone."""
        if self.clock.pump():
            world = self.session.world
            if (world.revision == self._synced and not self._lines
                    and self.session.executor is None):
                self.status_bar.set(time_s=self.session.time)
            else:
                self.sync()
        # Also while paused: a key (zoom, another arm) changes what the view shows.
        self.cell_view.redraw()

    def advance(self, ticks: int) -> int:
        """Step the session up to `ticks` ticks (fewer if something asks to halt)."""
        self._halt = False
        step = self.session.step
        done = 0
        while done < ticks and not self._halt:
            step(1)
            done += 1
        return done

    def halt(self) -> None:
        """Stop stepping after the current tick and pause the clock."""
        self._halt = True
        self.clock.pause()

    # ---- feeds
    def _on_event(self, ev: ChangeEvent) -> None:
        self._lines.append(event_line(ev.tick * self.session.world.dt, ev))
        if ev.dst == CLOSED_EMPTY:
            self._missed.append(ev.element)  # worded at the next sync, the step being over

    def _on_command(self, cmd: Command, refusal: str | None) -> None:
        self._lines.append(command_line(self.session.time, cmd, refusal))

    def say(self, message: str) -> None:
        """Show a refusal or notice in the status bar until the next one."""
        self._message = message
        self.sync()

    def sync(self) -> None:
        """Bring the panels up to date with the session (cheap: each skips what is unchanged)."""
        if not self._ready:
            return
        self._synced = self.session.world.revision
        snap = self.session.world.snapshot()
        panel = self.query_one(ElementPanel)
        if panel.opened is not None:  # its states and commands follow the element
            panel.open(panel.opened, element_detail(self.session.world.elements[panel.opened]))
        panel.show(snap.elements)
        if self._lines:
            lines, self._lines = self._lines, []
            self.event_log.add(lines)
        lead = self.session.lead
        view = self.cell_view
        view.selected_arm = lead.arm().name if self.teaching else None
        view.speed_level = lead.speed_level if self.teaching else None
        self._show_aim(view)
        if not self.autorun:
            view.redraw()
        self.status_bar.set(
            mode=self.mode_text(),
            time_s=self.session.time,
            speed=speed_text(self.clock.speed),
            arm=lead.selected if self.teaching else None,
            jog_level=lead.speed_level if self.teaching else None,
            recording=self.session.recorder is not None,
            message=self._message,
        )

    def _show_aim(self, view: CellView) -> None:
        lead, world = self.session.lead, self.session.world
        arm = lead.arm()
        missed, self._missed = self._missed, []
        if self.teaching and arm.gripper in missed:
            self._message = miss_reason(world, arm) or ""
        a = aim(world, arm) if self.teaching else None
        view.grasp = a.grasp if a is not None else None
        self.query_one(ToolReadout).show(a, lead.speed_level, view.zoomed)

    def mode_text(self) -> str:
        return self.mode

    @property
    def active_bindings(self) -> dict[str, ActiveBinding]:
        """Textual's, in the order the screen declares its keys (the footer shows them in this
        order and cuts the last ones): Textual keeps a key where a base class first bound it,
        which put tab and the arrows before save."""
        found = super().active_bindings
        order: dict[str, int] = {}
        for binding in type(self).BINDINGS:
            key = binding.key if isinstance(binding, Binding) else binding[0]
            order.setdefault(key, len(order))
        return dict(sorted(found.items(), key=lambda kv: order.get(kv[0], len(order))))

    # ---- help
    def action_help(self) -> None:
        from episodic_cli.tui.help import HelpScreen, key_help

        if isinstance(self.app.screen, CellScreen):
            self.app.push_screen(HelpScreen(f"{self.mode_text()} — keys", key_help(self)))

    def on_resize(self) -> None:
        # A narrow footer drops the gaps between keys, so that save and quit still fit.
        self.query_one(Footer).compact = self.size.width < 120

    # ---- lead-through keys
    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action in TEACH_ACTIONS:
            return self.teaching
        return True

    def action_select_arm(self) -> None:
        lead = self.session.lead
        other = "right" if lead.selected == "left" else "left"
        try:
            lead.select_arm(other)
        except ValueError as exc:  # a one-armed robot: say so, keep the arm
            self.say(str(exc))
            return
        self.say(f"{lead.arm().name} selected")

    def action_jog(self, dx: float, dy: float, dyaw: float = 0.0) -> None:
        refusal = self.session.lead.jog(dx, dy, dyaw)
        self.say(refusal or "")

    def action_grip(self) -> None:
        lead = self.session.lead
        arm = lead.arm()
        refusal = lead.toggle_grip()
        self.say(refusal or f"{arm.gripper}: {self.session.world.elements[arm.gripper].state}")

    def action_speed(self, level: int) -> None:
        self.session.lead.set_speed_level(level)
        self.say(f"jog speed {level}: {self.session.lead.increment:g} mm per press")

    def action_home(self) -> None:
        lead = self.session.lead
        self.say(lead.go_home() or f"{lead.arm().name} → home")

    def action_zoom(self) -> None:
        view = self.cell_view
        view.zoomed = not view.zoomed
        self.say("zoomed ×4 around the tool (z: the whole cell)" if view.zoomed
                 else "the whole cell")

    def action_stop_all(self) -> None:
        self.session.lead.stop_all()
        self.say("all motion stopped")

    # ---- the command palette
    def palette_entries(self) -> Iterable[PaletteEntry]:
        return valid_entries(self.session.world.elements, operator_only=not self.teaching)

    def run_palette_entry(self, entry: PaletteEntry) -> None:
        lead = self.session.lead
        if entry.operator:
            refusal = lead.operator(entry.element, entry.name)
        else:
            refusal = lead.command(entry.element, entry.name, None)
        self.say(refusal or f"{entry.text}")

    def on_asm_tree_state_selected(self, event: AsmTree.StateSelected) -> None:
        self.query_one("#detail", Static).update(event.text)

    # ---- the mouse: an arm or an element clicked in the drawing, an element's line clicked
    def on_cell_view_clicked(self, event: CellView.Clicked) -> None:
        hit = clicked(self.session.world, self.cell_view.tool_points(), event.point,
                      event.mm_per_cell)
        if hit is None:
            self.say("nothing there: click an arm, a tray or a machine")
            return
        picked = hit.arm is not None and self._pick_arm(hit.arm)
        self.open_element(hit.element, tell=not picked)

    def on_element_panel_picked(self, event: ElementPanel.Picked) -> None:
        panel = self.query_one(ElementPanel)
        if panel.opened == event.name:
            panel.open(None)
            return
        picked = event.name in self.cell_view.tool_points() and self._pick_arm(event.name)
        self.open_element(event.name, tell=not picked)

    def _pick_arm(self, arm: str) -> bool:
        """Select the arm to lead (teaching only); True when that was said."""
        if not self.teaching:
            return False  # the run's own motion: there is no arm to lead
        lead = self.session.lead
        try:
            lead.select_arm(lead.side_of(arm))
        except ValueError as exc:
            self.say(str(exc))
            return True
        self.say(f"{lead.arm().name} selected")
        return True

    def open_element(self, name: str, tell: bool = True) -> None:
        """Show an element's states (the current one marked) and its commands valid now."""
        el = self.session.world.elements[name]
        self.query_one(ElementPanel).open(name, element_detail(el))
        if tell:
            self.say(f"{name}: {el.machine.state(el.state).name}")
