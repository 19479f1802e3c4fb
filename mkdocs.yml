site_name: dynplate
site_description: Thin, flexible, slippery platelets in shear flow, to verified digits
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  generated/*.md
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    primary: indigo
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Scenes and physical units: guide/scenes.md
      - Commands: guide/commands.md
      - Run files, xarray and resume: guide/files.md
      - Accuracy on request and solve health: guide/accuracy.md
      - Sweeps and Dask clusters: guide/sweeps.md
      - Flexible platelets: guide/flexible.md
      - The dynamic shape mode: guide/dynamic-shape.md
      - Brownian rotation and rheology: guide/brownian-rheology.md
      - Sensitivities and inference: guide/inference.md
  - Tutorials:
      - Does my flake align, at what angle?: tutorials/align.md
      - A phase diagram on a Dask cluster: tutorials/phase-diagram.md
      - A flexible platelet at the paper's case: tutorials/flexible.md
      - Orientation statistics and viscosity: tutorials/suspension.md
      - What slip length does a measured angle imply?: tutorials/infer.md
  - Theory:
      - The model: theory/model.md
      - The numerical method: theory/method.md
      - Conventions: theory/conventions.md
  - Validation:
      - Measured against references: validation/index.md
      - The paper's claims beside ours: validation/paper-figures.md
      - Hard cases: validation/hard-cases.md
  - Performance: performance.md
  - API reference: api.md
  - Changelog: changelog.md
  - Contributing: contributing.md
