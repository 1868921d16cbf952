"""rl-baselines3-zoo hyperparameter files: the entry for an env ID, and ``--set key=value`` overrides.

Lookup follows rl-baselines3-zoo (``rl_zoo3/exp_manager.py``
``read_hyperparameters``): the file's entry for the env ID, else its
``default`` entry (no merging: entries share blocks through YAML anchors).
The packaged files are ``configs/agents/<algo>.yaml`` (read with
:mod:`constrained_envs.config_files`). An override's value is YAML
(``yaml.safe_load``, never ``eval``); dotted keys nest.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from agents.run_config import HarnessKeys
from constrained_envs.config_files import packaged_dir, read_yaml

#: The packaged ``configs/agents/`` folder (rl-baselines3-zoo hyperparameter files).
CONFIG_DIR = packaged_dir("agents")
#: Keys of a zoo entry the harness uses itself (popped before the constructor): the fields of
#: :class:`agents.run_config.HarnessKeys`.
HARNESS_KEYS = tuple(HarnessKeys.model_fields)
#: Zoo keys this harness does not implement (an error, never silently ignored).
UNSUPPORTED_ZOO_KEYS = ("frame_stack", "env_wrapper", "vec_env_wrapper", "callback", "monitor_kwargs",
                        "noise_type", "noise_std")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def default_config_path(algo: str) -> Path:
    """The packaged ``configs/agents/<algo>.yaml``."""
    return Path(str(CONFIG_DIR / f"{algo}.yaml"))


def read_yaml_file(path: Path, missing: str) -> Any:
    """The YAML content of ``path``; ``ValueError(missing)`` if absent, else :func:`read_yaml`'s errors."""
    if not path.is_file():
        raise ValueError(missing)
    return read_yaml(path)


def read_entry(path: str | Path, env_id: str) -> dict[str, Any]:
    """The zoo entry for ``env_id`` in ``path``, else its ``default`` entry (a copy)."""
    path = Path(path)
    table = read_yaml_file(path, f"config file {path} not found")
    if not isinstance(table, Mapping):
        raise ValueError(f"config file {path} must map env IDs (or 'default') to hyperparameters")
    key = env_id if env_id in table else "default"
    if key not in table:
        raise ValueError(f"no entry for {env_id!r} and no 'default' entry in {path}")
    entry = table[key]
    if not isinstance(entry, Mapping):
        raise ValueError(f"entry {key!r} of {path} must be a mapping, got {entry!r}")
    return copy.deepcopy(dict(entry))


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=[1, 2]"`` -> ``(["a", "b"], [1, 2])``; the value is YAML (``yaml.safe_load``, never eval).

    PyYAML reads ``1e-3`` as a string (YAML 1.1 floats need a dot), so a bare
    number in that form becomes a float.
    """
    key, sep, raw = text.partition("=")
    path = key.strip().split(".")
    if not sep or not all(path):
        raise ValueError(f"override {text!r} must be key=value (dotted keys for nesting)")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ValueError(f"override {text!r}: value is not valid YAML ({exc})") from None
    if isinstance(value, str) and _NUMBER.match(value.strip()):
        value = float(value)
    return path, value


def apply_overrides(entry: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Set each ``key.sub=value`` in ``entry`` (in place; intermediate mappings are created)."""
    for text in overrides:
        path, value = parse_override(text)
        node = entry
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ValueError(f"override {text!r}: {'.'.join(path[:i + 1])} is {child!r}, not a mapping")
            node = child
        node[path[-1]] = value
    return entry


def split_entry(entry: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(harness keys, constructor arguments) of a zoo entry; unsupported zoo keys are a ``ValueError``."""
    unsupported = sorted(set(entry) & set(UNSUPPORTED_ZOO_KEYS))
    if unsupported:
        raise ValueError(f"zoo key(s) {unsupported} are not supported by scripts/train.py")
    harness = {k: entry[k] for k in HARNESS_KEYS if k in entry}
    return harness, {k: v for k, v in entry.items() if k not in harness}


__all__ = ["CONFIG_DIR", "HARNESS_KEYS", "UNSUPPORTED_ZOO_KEYS", "apply_overrides", "default_config_path",
           "parse_override", "read_entry", "read_yaml_file", "split_entry"]
