"""The ``constrained-reproduce`` command (agents/cli/reproduce.py); needs the package installed (scripts/setup.sh)."""
from agents.cli.reproduce import main

if __name__ == "__main__":
    raise SystemExit(main())
