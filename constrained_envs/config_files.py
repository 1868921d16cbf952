"""The only reader of YAML configuration files: packaged ones and a user's own.

The packaged files are the repository's ``configs/`` folder, installed as the
package ``constrained_envs.configs`` (``pyproject.toml``), so a wheel reads
exactly what the clone reads; they are found with :mod:`importlib.resources`,
by sub-folder (``tasks``, ``baselines``, ``scenarios``, ``agents``, ...) and
file stem. A user's file is read by path.

Every failure is a ``ValueError`` naming the file: a missing or unreadable
file, YAML syntax, a tag PyYAML's safe loader does not construct (``!!python/...``),
a key given twice in one mapping. Nothing here turns a missing file into an
empty configuration. PyYAML is imported when a file is first read (the model
and the controllers import with numpy alone).
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

#: The package holding the repository's ``configs/`` folder.
PACKAGE = "constrained_envs.configs"
SUFFIXES = (".yaml", ".yml")


@cache
def _unique_key_loader() -> type:
    """PyYAML's safe loader, rejecting a key given twice in one mapping (merge keys ``<<`` may be overridden)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                if not isinstance(key, (str, int, float, bool)) and key is not None:
                    continue  # an unhashable key: the base class reports it
                if key in seen:
                    raise yaml.constructor.ConstructorError("while constructing a mapping", node.start_mark,
                                                            f"found duplicate key {key!r}", key_node.start_mark)
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def packaged_dir(folder: str) -> Traversable:
    """The packaged sub-folder ``folder`` of ``configs/`` (``ValueError`` if it does not exist)."""
    path = resources.files(PACKAGE).joinpath(folder)
    if not path.is_dir():
        raise ValueError(f"the installed package has no configs/{folder}/ folder ({PACKAGE} is incomplete)")
    return path


def packaged_names(folder: str) -> tuple[str, ...]:
    """Sorted stems of the YAML files in the packaged ``configs/<folder>/``."""
    return tuple(sorted(p.name.rsplit(".", 1)[0] for p in packaged_dir(folder).iterdir()
                        if p.is_file() and p.name.endswith(SUFFIXES)))


def packaged_path(folder: str, name: str) -> Traversable:
    """The packaged file ``configs/<folder>/<name>.yaml`` (``ValueError`` naming it and the known names)."""
    path = packaged_dir(folder).joinpath(f"{name}.yaml")
    if not path.is_file():
        raise ValueError(f"no configs/{folder}/{name}.yaml in the installed package; "
                         f"known: {list(packaged_names(folder))}")
    return path


def read_packaged(folder: str, name: str) -> Any:
    """The content of the packaged ``configs/<folder>/<name>.yaml``."""
    return read_yaml(packaged_path(folder, name), label=f"configs/{folder}/{name}.yaml")


def read_yaml(path: str | Path | Traversable, label: str | None = None) -> Any:
    """The content of the YAML file ``path`` (``label`` names it in errors; default: the path).

    ``ValueError`` naming the file when it is missing, unreadable, not valid
    YAML, uses a tag the safe loader does not construct, or repeats a key.
    """
    name = label or str(path)
    if isinstance(path, str):
        path = Path(path)
    try:
        if not path.is_file():
            raise ValueError(f"config file {name} not found")
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"config file {name} cannot be read: {exc}") from None
    import yaml

    try:
        return yaml.load(text, Loader=_unique_key_loader())  # noqa: S506 -- a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ValueError(f"config file {name} is not valid YAML: {_describe(exc)}") from None


def _describe(exc: Any) -> str:
    """One line: where (line, column) and what PyYAML found."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    context = getattr(exc, "context", None)
    return where + " ".join(f"{problem}{f' ({context})' if context else ''}".split())


def read_mapping(path: str | Path | Traversable, label: str | None = None) -> dict[str, Any]:
    """:func:`read_yaml` of a file whose top level must be a (non-empty) mapping."""
    data = read_yaml(path, label)
    if not isinstance(data, dict) or not data:
        raise ValueError(f"config file {label or path} must hold a mapping at its top level, got {data!r:.80}")
    return data


__all__ = ["PACKAGE", "packaged_dir", "packaged_names", "packaged_path", "read_mapping", "read_packaged",
           "read_yaml"]
