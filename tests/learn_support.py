"""Hand-made episodes for learner unit tests: the events a machine-tending demo produces.

The end-to-end tests record real episodes in the sim; these let the learner's rules be tested
one at a time, with every event under the test's control.
"""

from __future__ import annotations

from typing import Any

from episodic_cli.learn.episode import ElementInfo, Episode

ARM, GRIP = "yumi.left_arm", "yumi.left_gripper"
TRAY_STATES = ("empty", "partial", "full", "giving_object", "getting_object")

ELEMENTS = {
    ARM: ElementInfo("yumi", "yumi_arm", "robot_arm", ("standstill", "moving")),
    GRIP: ElementInfo("yumi", "smart_gripper", "gripper"),
    "infeed": ElementInfo("tray", "tray", "container", TRAY_STATES,
                          ("giving_object", "getting_object")),
    "good": ElementInfo("tray", "tray", "container", TRAY_STATES,
                        ("giving_object", "getting_object")),
    "bad": ElementInfo("tray", "tray", "container", TRAY_STATES,
                       ("giving_object", "getting_object")),
    "overflow": ElementInfo("bin", "bin", "container", ("empty", "partial", "full",
                            "getting_object"), ("getting_object",)),
    "tester": ElementInfo("test_machine", "test_machine", "machine", (),
                          ("giving_object", "getting_object")),
}
ACTIVE = {"giving_object", "getting_object"}


class Demo:
    """Builds the records of a demonstration, one tutor action at a time."""

    def __init__(self, **boot: str) -> None:
        self.t = 0
        self.state = {ARM: "standstill", GRIP: "open", "infeed": "full", "good": "empty",
                      "bad": "empty", "tester": "machine_empty", "overflow": "empty"}
        self.state.update(boot)
        self.records: list[dict[str, Any]] = [{"t": 0, "ev": "boot", "states": dict(self.state)}]
        self.pos = (450.0, 250.0)
        self.fill = {"infeed": 6, "good": 0, "bad": 0}

    def ev(self, el: str, dst: str, cause: str = "tutor", cmd: str | None = None) -> None:
        src = self.state[el]
        if src == dst:
            return
        self.records.append({"t": self.t, "ev": "state", "el": el, "from": src, "to": dst,
                             "active": dst in ACTIVE, "cause": cause, "cmd": cmd})
        self.state[el] = dst

    def wait(self, s: float) -> None:
        self.t += round(s * 100)

    def move(self, to: tuple[float, float], enter: tuple[str, str] | None = None,
             leave: tuple[str, str] | None = None, secs: float = 3.0) -> None:
        self.ev(ARM, "moving")
        steps = 10
        x0, y0 = self.pos
        for k in range(1, steps + 1):
            self.t += round(secs * 100 / steps)
            p = (x0 + (to[0] - x0) * k / steps, y0 + (to[1] - y0) * k / steps)
            self.records.append({"t": self.t, "ev": "pose", "arm": ARM, "x": p[0], "y": p[1],
                                 "yaw": 0.0})
            if k == 2 and leave:
                self.ev(leave[0], leave[1], "sim")
            if k == steps - 1 and enter:
                self.ev(enter[0], enter[1], "sim")
        self.pos = to
        self.wait(0.15)
        self.ev(ARM, "standstill")

    def grip(self, do: str, result: str | None = None) -> None:
        self.records.append({"t": self.t, "ev": "cmd", "el": GRIP, "name": do, "args": {},
                             "by": "tutor", "refused": None})
        self.ev(GRIP, "closing" if do == "close" else "opening", cmd=do)
        self.wait(1.0)
        self.ev(GRIP, result or ("holding" if do == "close" else "open"), "sim")

    def command(self, el: str, name: str, dst: str, delay: float = 0.5) -> None:
        self.records.append({"t": self.t, "ev": "cmd", "el": el, "name": name, "args": {},
                             "by": "tutor", "refused": None})
        self.wait(delay)
        self.ev(el, dst, "tutor", name)

    def cycle(self, result: str, out: str, first: bool = False) -> None:
        """One part: pick, test, sort into `out` by `result` (the paper's training)."""
        infeed_after = "partial"
        self.move((330, 430), enter=("infeed", "giving_object"),
                  leave=None if first else (out_prev(self), "partial"))
        self.grip("close")
        self.command("tester", "open_door", "ready_to_get")
        self.move((870, 330), enter=("tester", "getting_object"), leave=("infeed", infeed_after))
        self.grip("open")
        self.move((450, 250), leave=("tester", "part_loaded"))
        self.command("tester", "close_door", "machine_full")
        self.command("tester", "start_test", "test_running", delay=0.0)
        self.wait(3.0)
        self.ev("tester", f"result_{result}", "sim")
        self.wait(0.5)
        self.command("tester", "open_door", "ready_to_give")
        self.move((870, 330), enter=("tester", "giving_object"))
        self.grip("close")
        where = {"good": (600, 560), "bad": (870, 560), "overflow": (150, 600)}[out]
        self.move(where, enter=(out, "getting_object"),
                  leave=("tester", "ready_to_get"))
        self.grip("open")
        self.command("tester", "close_door", "machine_empty")
        self.last_out = out

    def end_at_infeed(self) -> None:
        self.move((330, 430), enter=("infeed", "giving_object"),
                  leave=(out_prev(self), "partial"))

    def episode(self, eid: str = "ep1", fix: dict[str, Any] | None = None) -> Episode:
        recs = [*self.records, {"t": self.t, "ev": "end"}]
        return Episode(eid, "machine_tending", 0.01, dict(ELEMENTS),
                       {ARM: {"home": [450.0, 250.0]}}, recs, fix)


def out_prev(d: Demo) -> str:
    return getattr(d, "last_out", "good")


def paper_training(first: str = "positive") -> Demo:
    """Two parts, one good and one bad, ending back at the infeed (the paper's training)."""
    d = Demo()
    second = "negative" if first == "positive" else "positive"
    d.cycle(first, "good" if first == "positive" else "bad", first=True)
    d.cycle(second, "good" if second == "positive" else "bad")
    d.end_at_infeed()
    return d


def full_tray_fix() -> Demo:
    """The fix shown after 'good entered full': carry on, and put the good part in the bin."""
    d = Demo(good="full", infeed="partial", tester="machine_empty")
    d.pos = (500, 480)
    d.last_out = "good"
    d.move((330, 430), enter=("infeed", "giving_object"))
    d.grip("close")
    d.command("tester", "open_door", "ready_to_get")
    d.move((870, 330), enter=("tester", "getting_object"), leave=("infeed", "partial"))
    d.grip("open")
    d.move((450, 250), leave=("tester", "part_loaded"))
    d.command("tester", "close_door", "machine_full")
    d.command("tester", "start_test", "test_running", delay=0.0)
    d.wait(3.0)
    d.ev("tester", "result_positive", "sim")
    d.wait(0.5)
    d.command("tester", "open_door", "ready_to_give")
    d.move((870, 330), enter=("tester", "giving_object"))
    d.grip("close")
    d.move((150, 600), enter=("overflow", "getting_object"), leave=("tester", "ready_to_get"))
    d.grip("open")
    d.command("tester", "close_door", "machine_empty")
    d.move((330, 430), enter=("infeed", "giving_object"), leave=("overflow", "partial"))
    return d


def behaviour(asm: Any) -> list[tuple[Any, ...]]:
    """The ASM's behaviour without ids or provenance: states in visiting order with their
    action and guarded successors. Two ASMs that behave the same give equal lists."""
    order: dict[str, int] = {}
    queue = [asm.first]
    while queue:
        sid = queue.pop(0)
        if sid in order:
            continue
        order[sid] = len(order)
        outs = sorted(asm.successors(sid), key=lambda t: t.condition.to_list())
        queue.extend(t.dst for t in outs)
    out = []
    for sid, _n in sorted(order.items(), key=lambda kv: kv[1]):
        st = asm.state(sid)
        succ = sorted((t.condition.to_list(), order[t.dst]) for t in asm.successors(sid))
        out.append((st.type, st.arm, st.actions[0].key(), tuple((tuple(c), d) for c, d in succ)))
    return out
