"""``python -m baselines.cli`` = ``auv-gym``."""

from baselines.cli import main

main()
