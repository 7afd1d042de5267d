# The documentation site: `python3 -m pip install '.[docs]' && python3 -m mkdocs build --strict`
# (or `mkdocs serve` to read it at http://127.0.0.1:8000). MkDocs Material with mkdocstrings:
# the guides stay the Markdown files in docs/, readable on their own.
site_name: tethersat
site_description: Dynamics of a tethered subsatellite in elliptical, non-equatorial orbits, with FMI 2.0 co-simulation FMUs
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    scheme: default
extra_css:
  - stylesheets/extra.css
# what the generated parts of the pages come from: the FMUs' tables and the schema
hooks:
  - tools/docs_hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            # the types are the signatures' (where they have them); the docstrings give what a
            # value is and its unit, not its type again
            docstring_options:
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            force_inspection: true   # SystemParams' fields and docstring come from the schema at import
            inherited_members: true
            show_attribute_values: false
            show_bases: false
            # no builtin type's docstring shown for an attribute (tools/griffe_builtins.py)
            extensions:
              - tools/griffe_builtins.py:NoBuiltinDocstrings
  - mkdocs-jupyter:
      include: ["examples/*.ipynb"]
      execute: !ENV [TETHERSAT_DOCS_EXECUTE, true]
      allow_errors: false
      include_source: true
      cache: false
markdown_extensions:
  - admonition
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guides:
      - Getting started: getting-started.md
      - The command line: cli.md
      - Scenarios and SSP: scenarios.md
      - The FMUs for FMI users: fmus.md
      - Receiving these FMUs: receiving.md
      - Deployment and retrieval: deployment.md
      - Sweeps and Dask: sweeps.md
      - The library: library.md
      - The model: model.md
      - Reproduction of the paper: reproduction.md
      - Benchmarks: benchmarks.md
      - Notes on the FMI tools: fmi-notes.md
      - Development: development.md
  - Examples:
      - Stability analysis: examples/stability.ipynb
      - A polar co-simulation: examples/polar_cosim.ipynb
      - A sweep, batched and on Dask: examples/sweep.ipynb
  - API reference:
      - Overview: api/index.md
      - Parameters and schema: api/params.md
      - Analysis: api/analysis.md
      - Simulation: api/simulation.md
      - Atmospheres: api/atmosphere.md
      - Deployment and retrieval: api/reel.md
      - Co-simulation: api/cosim.md
      - Errors: api/errors.md
