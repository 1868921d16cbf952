# The documentation site: `mkdocs serve` (http://127.0.0.1:8000) or `mkdocs build --strict` (into site/).
# Needs the docs extra (pip install -e ".[docs]"); the results pages are generated at build time from the
# committed results/ by docs/hooks/pages.py, so they always show what is committed.
site_name: constrained-envs
site_description: Gymnasium environments of a planar 2-link arm in constrained motion, the classic adaptive
  controllers of five papers as baselines, and a harness comparing them with RL agents.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
hooks:
  - docs/hooks/pages.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - environments/index.md
      - WallPolish: environments/wall-polish.md
      - CircleConstraint: environments/circle-constraint.md
      - FineMotion: environments/fine-motion.md
      - FreeMotion: environments/free-motion.md
      - PayloadTracking: environments/payload-tracking.md
      - Franka Panda (3-D): environments/panda.md
      - Scenarios: environments/scenarios.md
  - Controllers:
      - controllers/index.md
      - PD: controllers/pd.md
      - PD + feed-forward: controllers/pd-ff.md
      - Computed torque: controllers/computed-torque.md
      - Slotine-Li: controllers/slotine-li.md
      - Parra-Vega free motion: controllers/parra-vega-free.md
      - Parra-Vega position-force: controllers/parra-vega-force.md
      - Parra-Vega fine motion: controllers/parra-vega-fine.md
      - Su-Stepanenko: controllers/su-stepanenko.md
  - Model and simulation:
      - The arm model: model.md
      - The simulation: simulation.md
      - Metrics: metrics.md
  - How-to guides:
      - Train a residual agent: guides/train-residual.md
      - Add a controller: guides/add-controller.md
      - Add a task: guides/add-task.md
      - Run a study: guides/run-study.md
      - Read the study's statistics: guides/study-statistics.md
      - Record videos: guides/videos.md
  - Results:
      - results/index.md
      - Paper reproduction: results/reproduce/REPORT.md
      - Panda reproduction: results/panda/REPORT.md
      - Scenarios: results/scenarios/summary.md
      - Main job: results/compare/summary.md
      - Throughput: benchmarks.md
  - API reference:
      - reference/index.md
      - Environment: reference/env.md
      - Tasks: reference/tasks.md
      - Scenarios: reference/scenarios.md
      - Model: reference/model.md
      - Robots and the Panda: reference/robots.md
      - Simulation: reference/sim.md
      - Baselines: reference/baselines.md
      - Agents: reference/agents.md
      - Experiments: reference/experiments.md
