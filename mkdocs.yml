site_name: pantocli
site_description: Pantograph-catenary interaction -- finite element simulation and design studies
docs_dir: docs
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Getting started: index.md
  - The model and its validation: model.md
  - Commands and step types: commands.md
  - Config reference: config.md
  - Python API: api.md
  - Writing a step type: steps.md
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            docstring_style: numpy
            members_order: source
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
exclude_docs: |
  hooks.py
