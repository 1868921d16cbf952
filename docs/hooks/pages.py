"""MkDocs hooks of the site (``mkdocs.yml: hooks``): pages made from the committed files, so they follow the code.

* Results (:func:`on_files`): every file of ``results/`` (markdown, PNG, CSV,
  YAML) is added to the site at its own path, so the committed reports and
  their relative links and figures work unchanged; ``results/index.md`` lists
  what is committed, and each study ``results/study/<name>/`` (whatever studies
  are committed) gets ``results/study/<name>/index.md``: its summary, every
  figure of ``figures/`` and its cost.
* Markers in hand-written pages (:func:`on_page_markdown`), replaced from the code:
  ``<!-- yaml: configs/tasks/WallPolish.yaml -->`` (the file in a code block),
  ``<!-- docstring: constrained_envs.tasks.reward -->`` (a module's or class's
  docstring), ``<!-- docstring: constrained_envs.env.ConstrainedArmEnv#Rewards -->``
  (one ``## `` section of it) and ``<!-- scenario-table -->`` (every scenario
  of ``configs/scenarios/`` with its suite and description).
* Docstring roles (:func:`on_page_content`): ``:class:`~a.B``` is shown as code,
  and the code's references to the design notes (``SPEC §4.1``) link to the
  page of the site that covers that section.
"""

from __future__ import annotations

import ast
import re
import textwrap
from pathlib import Path

from mkdocs.structure.files import File, Files
from mkdocs.utils import get_relative_url

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"
#: File types of results/ that the site serves.
RESULT_SUFFIXES = (".md", ".png", ".csv", ".yaml", ".gif")
_MARKER = re.compile(r"<!--\s*(yaml|docstring|scenario-table):?\s*([^ ]*)\s*-->")
_ROLE = re.compile(r":(?:class|mod|func|meth|attr|data|exc|obj|ref):<code>(~?)([^<]+)</code>")
_SPEC = re.compile(r"SPEC §(\d+)(?:\.(\d+))?")
#: Design-notes section -> the page that covers it.
SPEC_PAGES = {
    "1": "model.md", "2": "model.md", "3": "controllers/index.md", "3.1": "controllers/pd.md",
    "3.2": "controllers/slotine-li.md", "3.3": "controllers/parra-vega-free.md",
    "3.4": "controllers/parra-vega-force.md", "3.5": "controllers/parra-vega-fine.md",
    "3.6": "controllers/su-stepanenko.md", "4": "environments/index.md", "4.1": "environments/wall-polish.md",
    "4.2": "environments/circle-constraint.md", "4.3": "environments/fine-motion.md",
    "4.4": "environments/free-motion.md", "5": "metrics.md", "6": "simulation.md", "7": "simulation.md",
    "8": "simulation.md",
}


# --- results pages ---------------------------------------------------------------------------------------
def committed_studies(results: Path = RESULTS) -> list[str]:
    """Names of the studies committed under ``results/study/`` (those with a ``summary.md``)."""
    return sorted(p.parent.name for p in (results / "study").glob("*/summary.md"))


def results_index(results: Path = RESULTS) -> str:
    """``results/index.md``: the committed results and the command that made each."""
    lines = ["# Results", "",
             "Every page here is made, when the site is built, from the files committed in `results/`; each "
             "folder is made by one command, which also checks a fresh run against it file by file "
             "(see [Getting started](../getting-started.md)).", "",
             "| what | page | made by |", "| --- | --- | --- |"]
    fixed = [("the papers' claims, reproduced or not", "reproduce/REPORT.md", "`constrained-reproduce`"),
             ("the papers' claims on the 7-joint Panda", "panda/REPORT.md", "`constrained-reproduce-panda`"),
             ("every baseline under every scenario suite", "scenarios/summary.md", "`constrained-evaluate` "
              "(the command is in the page)"),
             ("the main job: baselines and agents", "compare/summary.md", "`bash scripts/main.sh`")]
    for what, page, command in fixed:
        if (results / page).is_file():
            lines.append(f"| {what} | [{page}]({page}) | {command} |")
    for name in committed_studies(results):
        lines.append(f"| the study `{name}`: RL agents against the adaptive controllers | "
                     f"[study/{name}](study/{name}/index.md) | `constrained-study {name}` |")
    lines.append("| throughput | [benchmarks](../benchmarks.md) | `constrained-bench` |")
    return "\n".join(lines) + "\n"


def study_page(name: str, results: Path = RESULTS) -> str:
    """``results/study/<name>/index.md``: the study's summary, its figures and its cost."""
    folder = results / "study" / name
    parts = [_demote(folder.joinpath("summary.md").read_text(encoding="utf-8"), f"Study `{name}`")]
    figures = sorted((folder / "figures").glob("*.png"))
    if figures:
        parts.append("## Figures\n\n" + "\n\n".join(f"![{f.stem}](figures/{f.name})" for f in figures))
    if (folder / "cost.md").is_file():
        parts.append(_demote(folder.joinpath("cost.md").read_text(encoding="utf-8"), "Cost", level=2))
    files = ", ".join(f"[{p.name}]({p.name})" for p in sorted(folder.iterdir()) if p.suffix in (".csv", ".yaml"))
    parts.append(f"The committed files: {files}. Made by `constrained-study {name}`.")
    return "\n\n".join(parts) + "\n"


def _demote(text: str, title: str, level: int = 1) -> str:
    """``text`` under a heading ``title`` of ``level``, its own headings moved below it."""
    body = re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + level) + " ", text, flags=re.M)
    return f"{'#' * level} {title}\n\n{body}"


def on_files(files: Files, config) -> Files:
    for path in sorted(RESULTS.rglob("*")):
        if path.is_file() and path.suffix in RESULT_SUFFIXES:
            files.append(File.generated(config, path.relative_to(ROOT).as_posix(), abs_src_path=str(path)))
    files.append(File.generated(config, "results/index.md", content=results_index()))
    for name in committed_studies():
        files.append(File.generated(config, f"results/study/{name}/index.md", content=study_page(name)))
    return files


# --- markers ---------------------------------------------------------------------------------------------
def _source_of(dotted: str) -> tuple[Path, list[str]]:
    """The file of the longest module prefix of ``dotted`` and the rest (class, attribute) names."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:i])
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                return candidate, parts[i:]
    raise ValueError(f"docs marker: no module for {dotted!r}")


def docstring(dotted: str) -> str:
    """The docstring of a module or of a class in it (``module.Class``), read without importing it."""
    path, rest = _source_of(dotted)
    node: ast.AST = ast.parse(path.read_text(encoding="utf-8"))
    for name in rest:
        node = next((n for n in ast.iter_child_nodes(node)
                     if isinstance(n, (ast.ClassDef, ast.FunctionDef)) and n.name == name), None)
        if node is None:
            raise ValueError(f"docs marker: {dotted!r} not found in {path}")
    text = ast.get_docstring(node)
    if not text:
        raise ValueError(f"docs marker: {dotted!r} has no docstring")
    return text


def docstring_section(dotted: str, section: str) -> str:
    """The ``## section`` of a docstring (the Gymnasium env docstring's sections), without its heading."""
    text = docstring(dotted)
    match = re.search(rf"^## {re.escape(section)}\n(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    if match is None:
        raise ValueError(f"docs marker: {dotted!r} has no section {section!r}")
    return match.group(1).strip()


def _markdown_of_docstring(text: str) -> str:
    """A docstring as markdown: ``::`` ends a sentence, the indented block after it is a code block."""
    return re.sub(r"::\n", ":\n", textwrap.dedent(text))


def scenario_table() -> str:
    """Every scenario of ``configs/scenarios/``: suite, name, description."""
    from constrained_envs.scenarios import load_scenario, suite_members, suite_names

    rows = ["| suite | scenario | what it changes |", "| --- | --- | --- |"]
    for suite in suite_names():
        for name in suite_members(suite):
            description = load_scenario(name).description.replace("|", "\\|") or "—"
            rows.append(f"| `{suite}` | `{name}` | {description} |")
    return "\n".join(rows)


def _replacement(kind: str, argument: str) -> str:
    if kind == "yaml":
        return f"```yaml\n{(ROOT / argument).read_text(encoding='utf-8').rstrip()}\n```"
    if kind == "scenario-table":
        return scenario_table()
    dotted, _, section = argument.partition("#")
    return _markdown_of_docstring(docstring_section(dotted, section) if section else docstring(dotted))


def on_page_markdown(markdown: str, page, config, files) -> str:
    return _MARKER.sub(lambda m: _replacement(m.group(1), m.group(2)), markdown)


# --- rendered docstrings ---------------------------------------------------------------------------------
def _role(match: re.Match) -> str:
    name = match.group(2)
    return f"<code>{name.rsplit('.', 1)[-1] if match.group(1) else name}</code>"


def on_page_content(html: str, page, config, files: Files) -> str:
    html = _ROLE.sub(_role, html)

    def link(match: re.Match) -> str:
        key = f"{match.group(1)}.{match.group(2)}" if match.group(2) else match.group(1)
        target = files.get_file_from_path(SPEC_PAGES.get(key, SPEC_PAGES.get(match.group(1), "model.md")))
        if target is None:
            return match.group(0)
        return f'<a href="{get_relative_url(target.url, page.url)}">design notes §{key}</a>'

    def text(match: re.Match) -> str:  # only in text, never inside tags or attributes
        return ">" + re.sub(r"\bSPEC\b(?! §)", "the design notes", _SPEC.sub(link, match.group(1))) + "<"

    return re.sub(r">([^<]+)<", text, html)
