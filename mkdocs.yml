site_name: planner
site_description: >-
  Analytic arm-angle IK, exact feasible arm-angle sets and path planning for 7-DOF SRS arms
  (KUKA LBR iiwa)
docs_dir: docs
# --strict fails on a link to a missing page or anchor too.
validation:
  links:
    anchors: warn
    unrecognized_links: warn
# docs/hooks/ holds the build hooks, not pages.
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
# Build-time generation: the CLI reference comes from the argparse parser itself.
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              # Args entries naming two parameters at once ("robot, collision: ...")
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scene reference: scenes.md
  - Command line: cli.md
  - Python API: api.md
  - Outputs: outputs.md
  - Trajectories and ROS 2: trajectories.md
  - Base placement: placement.md
  - How it works: how-it-works.md
  - Robot descriptions: robots.md
  - Reliability and testing: reliability.md
  - Results:
      - Measurements: results/index.md
      - "Speed: profiles and peers (2026-12-22)": results/speed.md
      - Default suite report (2026-12-13): results/results.md
