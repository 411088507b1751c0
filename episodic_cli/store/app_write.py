"""Writing an app: as plain data (dicts, lists, rounded floats), and as the app file's YAML.

One shape for both outputs: the YAML layout below writes it, `apps show --format json` dumps it.
Sets are sorted, free-form mappings sorted by key, states and transitions kept in learned order:
the same app always gives the same data, hence the same bytes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli.model.asm import APP_FIXED_STATES, Action, Asm, AsmState, FixedTransition
from episodic_cli.store.yamlout import compact_number, flow, number

if TYPE_CHECKING:
    from episodic_cli.store.app_file import App

FORMAT = 2  # the app file format this episodic writes (it reads format 1 too)
# Format 2 adds the fixed states (Start, Init, Idle, Exception) and their transitions.


def plain(value: Any) -> Any:
    """A free-form value as plain data: mappings sorted by key, tuples as lists, floats rounded."""
    if isinstance(value, Mapping):
        return {str(k): plain(value[k]) for k in sorted(value, key=str)}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, float):
        return number(value)
    return value


def action_data(action: Action) -> dict[str, Any]:
    out: dict[str, Any] = {"do": action.do}
    if action.element is not None:
        out["element"] = action.element
    if action.target is not None:
        target = plain(action.target)
        if isinstance(target.get("point"), list):
            target["point"] = [compact_number(float(v)) for v in target["point"]]
        out["target"] = target
    if action.args is not None:
        out["args"] = plain(action.args)
    if action.via:
        out["via"] = [list(p) if isinstance(p[0], str) else
                      [compact_number(float(p[0])), compact_number(float(p[1])), *p[2:]]
                      for p in action.via]
    return out


def state_data(state: AsmState) -> dict[str, Any]:
    out: dict[str, Any] = {"id": state.id, "type": str(state.type)}  # plain, as a file has it
    if state.arm is not None:
        out["arm"] = state.arm
    if state.label:
        out["label"] = state.label
    out["do"] = [action_data(a) for a in state.actions]
    out["allowed"] = [[e, s] for e, s in sorted(state.allowed)]
    out["duration_s"] = number(float(state.duration_s))
    out["learned_from"] = [
        {"episode": p.episode, "t": [number(float(p.t_start)), number(float(p.t_end))]}
        for p in state.provenance
    ]
    return out


def asm_data(asm: Asm) -> dict[str, Any]:
    """The ASM as plain data, in the app file's key order; states in learned order."""
    return {
        "trigger": asm.trigger.to_list(),
        "first": asm.first,
        "states": [state_data(s) for s in asm.states],
        "transitions": [
            {"from": t.src, "to": t.dst, "when": t.condition.to_list()} for t in asm.transitions
        ],
    }


def fixed_data(t: FixedTransition) -> dict[str, Any]:
    out: dict[str, Any] = {"from": t.src, "to": t.dst, "event": t.on}
    if t.condition.literals:
        out["when"] = t.condition.to_list()
    return out


def frame_data(asm: Asm) -> dict[str, Any]:
    """The fixed states and their transitions, as the app file writes them."""
    return {"fixed_states": list(APP_FIXED_STATES),
            "fixed": [fixed_data(t) for t in asm.frame()]}


def app_data(app: App) -> dict[str, Any]:
    """The whole app file as plain data, `format` first."""
    order = {s.id: i for i, s in enumerate(app.asm.states)}

    def by_state(sid: str) -> tuple[int, str]:
        return order.get(sid, len(order)), sid

    return {
        "format": FORMAT,
        "name": app.name,
        "cell": app.cell,
        "cell_file": app.cell_file,
        "created": app.created,
        "updated": app.updated,
        "elements": {
            n: {"kind": app.elements[n].kind, "machine": app.elements[n].machine}
            for n in sorted(app.elements)
        },
        **asm_data(app.asm),
        **frame_data(app.asm),
        "allowed_extra": {
            sid: [[e, s] for e, s in sorted(app.allowed_extra[sid])]
            for sid in sorted(app.allowed_extra, key=by_state)
        },
        "episodes": list(app.episodes),
    }


def app_to_yaml(app: App) -> str:
    """The app file's text: same app, same bytes."""
    lines: list[str] = []
    for key, value in app_data(app).items():
        layout = _LAYOUT.get(key)
        lines.extend(layout(key, value) if layout else [f"{key}: {flow(value)}"])
    return "\n".join(lines) + "\n"


def _mapping_block(key: str, value: Mapping[str, Any]) -> list[str]:
    if not value:
        return [f"{key}: {{}}"]
    return [f"{key}:"] + [f"  {flow(k)}: {flow(v)}" for k, v in value.items()]


def _list_block(key: str, value: list[Any], indent: str = "") -> list[str]:
    if not value:
        return [f"{indent}{key}: []"]
    return [f"{indent}{key}:"] + [f"{indent}  - {flow(v)}" for v in value]


def _states_block(key: str, states: list[dict[str, Any]]) -> list[str]:
    if not states:
        return [f"{key}: []"]
    lines = [f"{key}:"]
    for state in states:
        for n, (k, v) in enumerate(state.items()):
            lead = "  - " if n == 0 else "    "
            if k in ("do", "learned_from"):
                lines.extend(_list_block(k, v, "    "))
            else:
                lines.append(f"{lead}{k}: {flow(v)}")
    return lines


_LAYOUT: Mapping[str, Callable[[str, Any], list[str]]] = {
    "elements": _mapping_block,
    "states": _states_block,
    "transitions": _list_block,
    "fixed": _list_block,
    "allowed_extra": _mapping_block,
    "episodes": _list_block,
}
