"""The optional compiled accelerator of the YuMi's glide planning (``_sweep_kernel``, C).

A glide along a move never made before is planned and swept in full: the joints solved along
the line and its speed profile (sim_profile.glide_plan), the clearance of what the arms
sweep (sim_sweep: hulls, gaps between grown polygons, the halving of a glide's points;
sim_glide.self_gap) and the zone crossings (sim_glide.zone_ticks). ``_sweep_kernel`` does
the same float operations in the same order in C, so every result is the same double as
the Python code's, to the bit (the clearance odometer and the state hash run on them); the
Python functions (``py_...``) stay the reference, and what the kernel does not take as it
is (an int where a float is expected, NaN in a hull) it hands to them.

The kernel is built when the plugin is installed, where a C compiler is at hand (setuptools,
an optional extension: without one the install goes on and the Python code runs).
``EPISODIC_NO_KERNEL=1`` in the environment turns it off (read at import).
"""

from __future__ import annotations

import os
from types import ModuleType

ENV = "EPISODIC_NO_KERNEL"


def load() -> ModuleType | None:
    """The compiled kernel, or None when it is turned off or not built."""
    if os.environ.get(ENV, "") not in ("", "0"):
        return None
    try:
        from episodic_yumi import _sweep_kernel  # type: ignore[attr-defined]
    except ImportError:
        return None
    return _sweep_kernel


KERNEL = load()
