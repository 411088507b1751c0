"""`python -m episodic_cli.bus cell serve …`: the `cell` commands without the rest of the CLI."""

from episodic_cli.bus.cli import main

main()
