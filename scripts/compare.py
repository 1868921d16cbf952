"""The ``constrained-compare`` command (agents/cli/compare.py); needs the package installed (scripts/setup.sh)."""
from agents.cli.compare import main

if __name__ == "__main__":
    raise SystemExit(main())
