"""The ``ctt`` command: argument parsing (types.py: typed options, one-line errors) and the subcommands (main.py)."""
