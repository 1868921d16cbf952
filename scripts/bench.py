"""The ``constrained-bench`` command (agents/cli/bench.py); needs the package installed (scripts/setup.sh)."""
from agents.cli.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
