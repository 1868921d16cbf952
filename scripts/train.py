"""The ``constrained-train`` command (agents/cli/train.py); needs the package installed (scripts/setup.sh)."""
from agents.cli.train import main

if __name__ == "__main__":
    raise SystemExit(main())
