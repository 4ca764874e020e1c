# The documentation site: `pip install -e ".[docs]" && python -m mkdocs serve` (or `build --strict`).
site_name: cilia-envs
site_description: Fast, validated environments for vibrated ciliary walkers.
docs_dir: docs
strict: true
# the env pages' generator is a script, not a page
exclude_docs: |
  *.py
hooks:
  - docs/sphinx_roles.py  # Sphinx roles on the pages become links, as in the API reference
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html  # the gallery's <figure> captions
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:  # the home page includes README.md
      base_path: [.]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/sphinx_roles.py  # the docstrings' Sphinx roles become links
            docstring_style: google
            docstring_options:
              # Numba kernels take unannotated arguments (envs/walker_interval.py, physics/cilium/kernels.py)
              # and physics/cilium/kernels.py:165 (`rhs`) documents two arguments on one line
              # ("X, F: ..."), which griffe reads as one unknown parameter. griffe loads the package
              # once, so these cannot be switched off per page; broken links still fail the build.
              warn_missing_types: false
              warn_unknown_params: false
            show_submodules: true
            show_if_no_docstring: true  # every public constant and field, so roles can link them
            show_source: false
            members_order: source
            heading_level: 2
            show_root_heading: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
nav:
  - Home: index.md
  - Environments:
      - CiliaWalker1D-v0: envs/CiliaWalker1D-v0.md
      - CiliaWalker2D-v0: envs/CiliaWalker2D-v0.md
      - CiliaSingleCilium-v0: envs/CiliaSingleCilium-v0.md
      - CiliaSwarm-v0: envs/CiliaSwarm-v0.md
      - The Gamma map: envs/vibration.md
      - Gamma protocols (control): envs/control.md
  - Saving and restoring: saving.md
  - Figure gallery: gallery.md
  - Benchmarks: benchmarks.md
  - Accuracy (work-precision): accuracy.md
  - Reproducing the paper: reproducing.md
  - Physics: physics.md
  - Analysis: analysis.md
  - Sweeps: sweeps.md
  - Swarm (PettingZoo): swarm.md
  - Single cilium: cilium.md
  - Agents: agents.md
  - Protocol model (MDP): protocol_model.md
  - Versions and env ids: versioning.md
  - Development: development.md
  - API reference:
      - cilia_envs.physics: api/physics.md
      - cilia_envs.analysis: api/analysis.md
      - cilia_envs.envs: api/envs.md
      - cilia_envs.stats: api/stats.md
      - cilia_envs.accuracy: api/accuracy.md
      - cilia_envs.sweep: api/sweep.md
      - cilia_envs.schedules: api/schedules.md
      - cilia_envs.rendering: api/rendering.md
      - cilia_envs.errors: api/errors.md
      - cilia_envs.validation: api/validation.md
