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


# --- transitive imports: what importing a module loads, in a fresh interpreter -------------------
HEAVY = ("pybullet", "gymnasium", "pydantic", "yaml")
#: Modules that load a simulator or gymnasium when imported (everything else must not).
SIMULATOR_MODULES = {"constrained_envs.env", "constrained_envs.sim.arm_sim", "constrained_envs.sim.render",
                     "constrained_envs.sim.scene",
                     # the Panda's env, loop and simulation (the panda extra)
                     "constrained_envs.panda.env", "constrained_envs.panda.loop", "constrained_envs.sim.panda_sim"}
#: Modules that import with numpy alone: the model, the plain-float math, the interfaces, the sensor model.
NUMPY_ONLY = {"constrained_envs", "constrained_envs.registration", "constrained_envs.interfaces",
              "constrained_envs.model", "constrained_envs.model.constraints", "constrained_envs.model.dynamics",
              "constrained_envs.model.kinematics", "constrained_envs.model.params", "constrained_envs.model.planar",
              "constrained_envs.sensing", "constrained_envs.observation", "constrained_envs.trace",
              "constrained_envs.config_files", "constrained_envs.controllers", "constrained_envs.sim",
              "constrained_envs.sim.contact", "constrained_envs.sim.urdf"}
#: The controllers' gain schemas (pydantic), imported when a controller's ``Gains`` is first read.
GAIN_SCHEMA_MODULES = {"baselines.gains", "baselines.ndof.gains"}


def _module_names(package: str) -> list[str]:
    names = []
    for path in _modules(package):
        parts = path.relative_to(REPO).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _loaded_by(modules: list[str]) -> dict[str, list[str]]:
    """For each module, the HEAVY packages that importing it (alone, in a fresh interpreter) loads."""
    import json
    import subprocess
    import sys

    code = ("import importlib, json, subprocess, sys\n"
            f"mods, heavy = {modules!r}, {HEAVY!r}\n"
            "out = {}\n"
            "for m in mods:\n"
            "    r = subprocess.run([sys.executable, '-c', f'import sys, {m}; import json; '\n"
            "                        f'print(json.dumps([h for h in {heavy!r} if h in sys.modules]))'],\n"
            "                       capture_output=True, text=True, check=True)\n"
            "    out[m] = json.loads(r.stdout.strip().splitlines()[-1])\n"
            "print(json.dumps(out))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_transitive_imports_load_a_simulator_or_gymnasium_only_where_one_is_made():
    modules = _module_names("constrained_envs") + _module_names("baselines")
    loaded = _loaded_by(modules)
    heavy_sim = {m for m, found in loaded.items() if {"pybullet", "gymnasium"} & set(found)}
    assert heavy_sim == SIMULATOR_MODULES
    assert {m for m, found in loaded.items() if not found} >= NUMPY_ONLY
    # the controllers: numpy alone; pydantic only in their gain schemas' own modules
    assert {m: found for m, found in loaded.items() if m.startswith("baselines") and m not in GAIN_SCHEMA_MODULES
            and found} == {}
    assert all(loaded[m] == ["pydantic"] for m in GAIN_SCHEMA_MODULES)


def test_the_controllers_import_with_numpy_alone_and_load_their_schemas_when_built():
    """``import baselines`` loads none of HEAVY; a controller's ``Gains`` is its schema class, imported
    (with pydantic) on first access; building one validates its gains; its math runs with no simulator."""
    import json
    import subprocess
    import sys

    code = ("import json, sys\n"
            f"heavy = {HEAVY!r}\n"
            "import numpy as np\n"
            "import baselines\n"
            "from baselines.common import sat\n"
            "at_import = [h for h in heavy if h in sys.modules]\n"
            "smooth_sign = sat(0.3, 0.1)\n"
            "after_math = [h for h in heavy if h in sys.modules]\n"
            "schema = baselines.controller_class('pd').Gains\n"
            "c = baselines.make_controller('pd', K_P=[3.0, 4.0])\n"
            "print(json.dumps({'at_import': at_import, 'after_math': after_math, 'sat': smooth_sign,\n"
            "                  'schema': f'{schema.__module__}.{schema.__qualname__}', 'K_P': list(c.gains.K_P),\n"
            "                  'built': [h for h in heavy if h in sys.modules]}))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["at_import"] == [] and out["after_math"] == []
    assert out["sat"] == pytest.approx(0.3 / 0.4, rel=1e-15)
    assert out["schema"] == "baselines.gains.PDGains"
    assert out["K_P"] == [3.0, 4.0]
    assert set(out["built"]) == {"pydantic", "yaml"}  # validation and the gain file, never a simulator
