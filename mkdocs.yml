# The docs site: `mkdocs build --strict` (tests/python/test_docs.py builds it with warnings
# as errors). Needs the docs extra: pip install ".[docs]" (the test extra includes it).
site_name: rac - robust adaptive task-space control
site_description: Soltanpour & Shafiei (2010), eq. (38), as a C++17 library with Python bindings
docs_dir: docs
site_dir: site
use_directory_urls: false
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
exclude_docs: |
  hooks.py
  mujoco_README_SECTION.md
hooks:
  - docs/hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: false
            separate_signature: true
# Pages of other guides (arm.md, task_space.md, adaptation.md, faults.md, ...) are added
# under "Guides" by docs/hooks.py when they exist.
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Tutorials:
      - The paper's scenario, step by step: tutorials/first_run.md
      - Your own loop in Python: tutorials/control_loop.md
      - Scenarios as files, figures and animations: tutorials/provenance.md
      - Your own arm, from its URDF: tutorials/your_own_arm.md
  - Guides:
      - The comparison study: study.md
      - MuJoCo as an independent plant: mujoco.md
  - Errata: errata.md
  - API:
      - Python: api/python.md
      - C++: api/cpp.md
  - Changelog: changelog.md
