"""Command-line values converted without pydantic: the plain types our commands take.

Typer 0.29 converts every parameter that is not a plain flag through a pydantic TypeAdapter,
and importing pydantic costs 150–230 ms on every command (more than all of Typer). Our
commands take only str, int, float, bool, Path, their `| None` forms and lists of them; for those a
conversion of our own gives Typer the same values, and `coerce_cli_path` (Typer's own) still
does the path checks (exists, dir_okay, resolve_path). Anything else — ranges, enums, files,
a type we do not know — goes to Typer's own builder, pydantic and all. Installed once by
`episodic_cli.cli.main`; a Typer without these internals is left as it is.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

# worded as cli/help.py words Typer's own conversions: "'abc' is not a whole number"
_LEAVES: dict[type, str] = {str: "text", int: "a whole number", float: "a number",
                            bool: "true or false"}
_TRUE, _FALSE = {"1", "true", "t", "yes", "y", "on"}, {"0", "false", "f", "no", "n", "off"}


def _optional_of(annotation: Any) -> Any:
    """X for `X | None` (or Optional[X]); the annotation itself otherwise."""
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def install() -> bool:
    """Route plain parameter types around pydantic; True when Typer's internals were found."""
    try:
        from typer import _coercion, _param_types, core
        from typer._click.exceptions import BadParameter

        original = core.build_runtime_param
        base = _coercion.RuntimeParam
    except (ImportError, AttributeError):
        return False
    if getattr(original, "episodic_light", False):
        return True

    @dataclass(frozen=True)
    class LightParam(base):  # type: ignore[misc,valid-type]
        """A parameter's type with its `convert` function (applied to each item if `many`)."""

        convert: Callable[[Any, Any, Any], Any] = str
        many: bool = False

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            if self.many:
                items = value if isinstance(value, list | tuple) else [value]
                return [self.convert(v, param, ctx) for v in items]
            return self.convert(value, param, ctx)

    def leaf(annotation: Any, info: Any) -> Callable[[Any, Any, Any], Any] | None:
        if isinstance(annotation, type) and issubclass(annotation, Path):
            def to_path(value: Any, param: Any, ctx: Any) -> Any:
                path = value if isinstance(value, annotation) else annotation(value)
                return _param_types.coerce_cli_path(path, info, path_type=annotation,
                                                    param=param, ctx=ctx)
            return to_path
        if annotation not in _LEAVES or _param_types.routes_to_path(annotation, info):
            return None
        kind = _LEAVES[annotation]

        def to_leaf(value: Any, param: Any, ctx: Any) -> Any:
            if isinstance(value, annotation) and (annotation is bool or
                                                  not isinstance(value, bool)):
                return value
            if annotation is bool and str(value).strip().lower() in _TRUE | _FALSE:
                return str(value).strip().lower() in _TRUE
            try:
                if annotation is bool:
                    raise ValueError(value)
                return annotation(value)
            except (TypeError, ValueError):
                raise BadParameter(f"{value!r} is not {kind}", ctx=ctx,
                                   param=param) from None
        return to_leaf

    def build(descriptor: Any) -> Any:
        info = descriptor.parameter_info
        light = None
        if descriptor.file_annotation is None and info.min is None and info.max is None:
            annotation = _optional_of(descriptor.validation_annotation)
            many = typing.get_origin(annotation) is list
            if many:
                (annotation,) = typing.get_args(annotation) or (str,)
            convert = leaf(_optional_of(annotation), info)
            if convert is not None:
                light = LightParam(parameter_info=info, annotation=descriptor.annotation,
                                   convert=convert, many=many)
        return light if light is not None else original(descriptor)

    build.episodic_light = True  # type: ignore[attr-defined]
    core.build_runtime_param = build
    return True
