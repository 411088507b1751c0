"""The remote cell: a cell served over the bus by `episodic cell serve`, and its clients.

The server side (`server.py`) owns the world and answers the cell protocol (`messages.py`,
checked by `checks.py`); the client side (`cell.py`, `session.py`, `apps.py`) drives it as the
in-process session drives a world: a mirror of the world's elements (`mirror.py`), requests on
one line that survives a lost broker (`request_line.py`, `rebuild.py`), the cell's heartbeat
(`heartbeat.py`) and its lease (`lease.py`), taken with the hello that opens the cell
(`opening.py`). Lock-step steps the cell in batches as far as the executor allows
(`stepping.py`); a headless run lets the cell run a stand-in of the executor ahead
(`ahead_messages.py`, `stand_in.py`), whose record (`ahead_frames.py`) the client replays
through its own executor (`ahead_replay.py`).

The bus underneath is `episodic_cli.bus`: this package builds on it, and importing the bus loads
nothing of this one (tests/test_imports.py).

Nothing is imported here: each module is loaded when it is used.
"""
