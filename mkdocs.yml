site_name: phantom_ctrl
site_description: Impedance control with disturbance observers and learned internal dynamics, on Pinocchio.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Design: design.md
  - Algorithms: algorithms.md
  - The PHANToM model: phantom-model.md
  - Learning from recorded logs: learn_from_logs.md
  - Exporting the learned model: export.md
  - The 3D replay: replay.md
  - Benchmarks: benchmarks.md
  - Experiments:
      - experiments/index.md
      - Fig. 3 — observers: experiments/fig3-observers.md
      - The framework: experiments/framework.md
      - Fig. 4 — networks: experiments/fig4-networks.md
      - Learning curve: experiments/learning-curve.md
      - Figs. 5 and 6 — model error: experiments/fig5-fig6-model-error.md
      - Fig. 7 — virtual fixture: experiments/fig7-virtual-fixture.md
      - Set point with a human push: experiments/hri-setpoint.md
      - Collision detection: experiments/collision-detection.md
  - API reference:
      - api/index.md
      - Subpackages: api/subpackages.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
