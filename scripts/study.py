"""Run an RL-vs-adaptive study (``constrained-study``): see agents/cli/study.py."""

import sys

from agents.cli.study import main

if __name__ == "__main__":
    sys.exit(main())
