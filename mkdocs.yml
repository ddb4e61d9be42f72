site_name: viability
site_description: Certified viable joint limits for MPC and QP-IK robot controllers.
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
nav:
  - Home: index.md
  - Theory and the optimality proof: theory.md
  - Certification and the guarantee: certification.md
  - Robot files: robots.md
  - ROS 2 robots: ros2.md
  - IK integrations: ik.md
  - Many robots at once: batch.md
  - The MPC: mpc.md
  - The compiled core: realtime.md
  - Jerk-limited joints: jerk.md
  - Performance: performance.md
  - Verification: verification.md
  - Reproducing the paper: reproducing.md
  - Command line: cli.md
  - Layout: layout.md
  - API reference:
      - Overview: api/index.md
      - viability: api/viability.md
      - limits: api/limits.md
      - sets: api/sets.md
      - certify: api/certify.md
      - jerk: api/jerk.md
      - mpc: api/mpc.md
      - io: api/io.md
      - integrations: api/integrations.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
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
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
