"""First-party element kinds for machine tending: tray, test machine, bin, part."""

from collections.abc import Callable

from episodic_cli.api import ElementKind, hookimpl
from episodic_tending.kinds import KINDS

API_VERSION = 1


@hookimpl
def register_element_kinds(register: Callable[[ElementKind], None]) -> None:
    for kind in KINDS:
        register(kind)
