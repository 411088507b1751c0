"""Running learned apps: the executor, exceptions, the session the TUI and headless share."""
