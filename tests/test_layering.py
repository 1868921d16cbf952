"""Dependencies point one way: constrained_envs ← baselines ← agents, and only sim/ talks to PyBullet.

Static checks of every module's imports (``import x``, ``from x import y``,
``importlib.import_module("x")``, ``__import__("x")``), so a lazy import inside a
function counts too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def imported_modules(path: Path) -> set[str]:
    """Top-level and dotted module names ``path`` imports, wherever the import statement is."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__"):
                found.add(node.args[0].value)
    return found


def _modules(package: str) -> list[Path]:
    return sorted((REPO / package).rglob("*.py"))


def _offenders(package: str, forbidden: tuple[str, ...], allowed_dir: str | None = None) -> dict[str, list[str]]:
    out = {}
    for path in _modules(package):
        if allowed_dir is not None and (REPO / allowed_dir) in path.parents:
            continue
        bad = sorted(m for m in imported_modules(path) if m.split(".")[0] in forbidden)
        if bad:
            out[str(path.relative_to(REPO))] = bad
    return out


def test_the_checker_sees_every_kind_of_import(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("import a.b\nfrom c import d\ndef f():\n    import importlib\n"
                   "    importlib.import_module('e.f')\n    __import__('g')\n    from . import h\n")
    assert imported_modules(src) == {"a.b", "c", "importlib", "e.f", "g"}


def test_constrained_envs_imports_neither_baselines_nor_agents():
    assert _offenders("constrained_envs", ("baselines", "agents")) == {}


def test_baselines_does_not_import_agents():
    assert _offenders("baselines", ("agents",)) == {}


@pytest.mark.parametrize("package", ["constrained_envs", "baselines"])
def test_only_the_sim_package_imports_pybullet(package):
    assert _offenders(package, ("pybullet", "pybullet_data", "pybullet_utils"), "constrained_envs/sim") == {}
