"""The terminal UI: one Textual app, a teach screen and a run screen, over a `Session`.

Import `episodic_cli.tui.entry` for the functions the CLI calls; nothing here is imported by
the headless commands, so they never pay for Textual.
"""
