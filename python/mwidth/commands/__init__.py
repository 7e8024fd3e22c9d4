"""Subcommands of the ``mwidth`` CLI, one module each (see mwidth.cli)."""
