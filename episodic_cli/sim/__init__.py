"""The simulated cell: a deterministic top-down pymunk world, its bridges and lead-through.

Its modules import pymunk (``world``, ``parts``, ``digest``); this package itself imports
nothing, so that ``episodic_cli.sim.aim`` or ``sim.leadthrough`` load only what they use. The
contract the world implements (port, bridge base classes, geometry, snapshot) is in
``episodic_cli.cell``, which needs no simulator; the domain (model, learn, run) imports
neither.
"""
