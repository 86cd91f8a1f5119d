"""`python -m planner`: the same as the `planner` command."""

from .cli import main_entry

main_entry()
