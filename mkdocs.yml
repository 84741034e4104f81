# The API reference, built from the docstrings: mkdocs build --strict (CI does).
site_name: polyrl API reference
docs_dir: docs/api
site_dir: site
strict: true
nav:
  - Overview: index.md
  - Training and results: training.md
  - The action chain: chain.md
  - Exploration strategies: strategies.md
  - Stable-Baselines3: sb3.md
  - Settings: settings.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
