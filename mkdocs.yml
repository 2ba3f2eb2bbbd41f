site_name: tether_jax
site_description: A differentiable JAX simulator of space tether systems (slosh tow, massive-tether deployment)
repo_name: tether_jax
docs_dir: docs
site_dir: build/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle: {icon: material/brightness-7, name: dark mode}
    - scheme: slate
      primary: indigo
      toggle: {icon: material/brightness-4, name: light mode}

# the notebooks (executed, see docs/_hooks.py) and experiments/README.md come from
# outside docs/; docs/_hooks.py adds them and checks that every public name is documented
hooks:
  - docs/_hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocs-jupyter:
      include: ["notebooks/*.ipynb"]
      execute: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/_griffe_docstrings.py:ProjectDocstrings
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
              returns_multiple_items: false
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            inherited_members: false
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: false
            heading_level: 2
            show_symbol_type_heading: true
            show_symbol_type_toc: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Slosh tow: tow.md
      - Deployment of a massive tether: deployment.md
      - Orbital environment: environment.md
      - Sweeps: sweeps.md
      - Design: design.md
      - Running on a cluster: cluster.md
      - Experiments vs the papers: experiments/README.md
  - Notebooks: []   # every notebooks/*.ipynb, filled in by docs/_hooks.py
  - API reference:
      - tether_jax: api/index.md
      - tether_jax.tow: api/tow.md
      - tether_jax.tether: api/tether.md
      - tether_jax.environment: api/environment.md
      - tether_jax.studies: api/studies.md
      - tether_jax.design: api/design.md
      - Command line: api/cli.md

exclude_docs: |
  _hooks.py
  _griffe_docstrings.py
