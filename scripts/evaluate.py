"""The ``constrained-evaluate`` command (agents/cli/evaluate.py); needs the package installed (scripts/setup.sh)."""
from agents.cli.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
