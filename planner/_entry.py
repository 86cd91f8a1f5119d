"""The `planner` command's entry: the signal handler first, before anything else is imported."""

from planner.app.interrupts import install

install()  # at import: Ctrl-C from here on is one line and exit 130, never a traceback


def main() -> None:
    """Run the command (`planner.app.cli.main_entry`); never returns."""
    from planner.app.cli import main_entry

    main_entry()
