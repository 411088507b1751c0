"""The ABB YuMi (IRB 14000) for episodic: two arms and two SmartGrippers."""

from collections.abc import Callable

from episodic_cli.api import ElementKind, hookimpl
from episodic_yumi.kinds import YUMI_KIND

API_VERSION = 1


@hookimpl
def register_element_kinds(register: Callable[[ElementKind], None]) -> None:
    register(YUMI_KIND)
