"""The cell contract: what every cell backend implements, written once, without a simulator.

- ``port``: ``CellPort`` (the running cell as the recorder, the tutor, the executor and the
  session use it) and ``LeadThroughPort`` (the hands on its robot);
- ``bridge``: the base classes of an element kind's cell half (``Bridge``, ``Tool``,
  ``Obstacle``, ``RobotArm``, ``MotionStatus``), opt-in glide deferral (``GlidingBridge``);
- ``geometry``: ``Point``, ``Rect``, ``Zone``;
- ``snapshot``: the plain-data picture of a cell (``Snapshot``, ``Canvas``, shapes, layers);
- ``parts``: ``PART_RADIUS``, ``PartInfo``; ``errors``: ``SimError``.

Nothing here imports pymunk (a test checks it): the simulated world (``episodic_cli.sim``)
implements this contract, and a bridge to real hardware can too. Plugins use these names
through ``episodic_cli.api``.
"""
