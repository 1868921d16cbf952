"""The site's generated pages follow the committed files: the results index lists whatever studies are committed,
a study page shows its summary, every figure and its cost, and the markers of hand-written pages are filled from
the code (a missing docstring section is an error, not an empty page)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("mkdocs")
REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("docs_pages", REPO / "docs" / "hooks" / "pages.py")
pages = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pages)


def _study(results: Path, name: str, figures: tuple[str, ...]) -> None:
    folder = results / "study" / name
    (folder / "figures").mkdir(parents=True)
    (folder / "summary.md").write_text(f"# Study {name}\n\n## Setup\n\ntext\n")
    (folder / "cost.md").write_text("# Cost\n\n10 core-minutes\n")
    (folder / "episodes.csv").write_text("policy\n")
    for f in figures:
        (folder / "figures" / f).write_bytes(b"png")


def test_the_results_index_lists_whatever_studies_are_committed(tmp_path):
    _study(tmp_path, "fair", ("iqm.png",))
    (tmp_path / "reproduce").mkdir()
    (tmp_path / "reproduce" / "REPORT.md").write_text("# Report\n")
    index = pages.results_index(tmp_path)
    assert "[study/fair](study/fair/index.md)" in index and "standard" not in index
    assert "[reproduce/REPORT.md](reproduce/REPORT.md)" in index and "scenarios/summary.md" not in index
    assert pages.committed_studies(tmp_path) == ["fair"]


def test_a_study_page_shows_its_summary_every_figure_and_its_cost(tmp_path):
    _study(tmp_path, "fair", ("profiles.png", "iqm.png"))
    page = pages.study_page("fair", tmp_path)
    assert page.startswith("# Study `fair`\n\n## Study fair\n\n### Setup")  # its headings moved below the title
    assert page.index("![iqm](figures/iqm.png)") < page.index("![profiles](figures/profiles.png)")
    assert "## Cost" in page and "10 core-minutes" in page and "[episodes.csv](episodes.csv)" in page


def test_markers_are_filled_from_the_code():
    text = pages.on_page_markdown("<!-- docstring: constrained_envs.env.ConstrainedArmEnv#Rewards -->\n"
                                  "<!-- yaml: configs/tasks/FineMotion.yaml -->\n<!-- scenario-table -->", None,
                                  None, None)
    assert "dense" in text and "clipped" in text  # the reward variants, as the env docstring has them
    assert "mirror_x:" in text and "| `friction` | `friction_0.1` |" in text
    with pytest.raises(ValueError, match="no section 'Nope'"):
        pages.docstring_section("constrained_envs.env.ConstrainedArmEnv", "Nope")
