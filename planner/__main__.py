"""`python -m planner`: the same as the `planner` command."""

from planner.app.interrupts import install

install()  # before anything heavy is imported: Ctrl-C from here on exits 130 with one line

from planner.app.cli import main_entry  # noqa: E402

main_entry()
