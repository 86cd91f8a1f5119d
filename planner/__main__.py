"""`python -m planner`: the same as the `planner` command."""

from planner._entry import main  # installs the signal handler before anything heavy

main()
