"""The optional compiled accelerator of the sweep clearance (``_sweep_kernel``, C).

A cold glide (a move never made before) spends most of its planning in the clearance of what
the arms sweep: hulls, gaps between grown polygons, the halving of a glide's points
(sim_shapes, sim_sweep, sim_glide.self_gap). ``_sweep_kernel`` does the same float
operations in the same order in C, so every result is the same double as the Python
code's, to the bit (the clearance odometer and the state hash run on them); the Python
functions stay the reference, and what the kernel does not take as it is (an int where a
float is expected, NaN in a hull) it hands to them.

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
