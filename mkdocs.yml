site_name: toolbox
site_description: Contextual sequence optimization (ConSeqOpt) of control libraries on Drake.
docs_dir: docs
exclude_docs: |
  scripts/
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 3
            members_order: source
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Tutorials:
      - Quickstart: tutorials/quickstart.md
      - Your own robot: tutorials/robot.md
      - Your own scenes: tutorials/scenes.md
      - A rover map: tutorials/rover-map.md
  - How-to:
      - Resume a run: howto/resume.md
      - Parallel and Dask runs: howto/parallel-dask.md
      - Fetch datasets: howto/datasets.md
      - Plan with a saved model: howto/planning-api.md
      - Use the learning library: howto/library.md
      - Add a domain: howto/domain.md
      - Run the tests: howto/tests.md
  - Reference:
      - Scenario fields: reference/scenario.md
      - Commands: reference/commands.md
      - Reports and results.json: reference/reports.md
      - Python API: reference/api.md
  - Results:
      - Reference results: results/index.md
      - manipulation_paper: results/manipulation_paper.md
      - mbm_panda: results/mbm_panda.md
      - mbm_panda_paper_seeds: results/mbm_panda_paper_seeds.md
      - mbm_panda_data_library: results/mbm_panda_data_library.md
      - mbm_panda_data_library_chomp100: results/mbm_panda_data_library_chomp100.md
      - mbm_panda_data_library_edges: results/mbm_panda_data_library_edges.md
      - mbm_panda_both_libraries: results/mbm_panda_both_libraries.md
      - mbm_panda_family_holdout: results/mbm_panda_family_holdout.md
      - mbm_ur5: results/mbm_ur5.md
      - "MotionBenchMaker Panda: the ablation": results/mbm_panda_ablation.md
      - navigation_paper: results/navigation_paper.md
      - navigation_paper_dagger: results/navigation_paper_dagger.md
      - navigation_paper_world_textons: results/navigation_paper_world_textons.md
      - navigation_regimes: results/navigation_regimes.md
      - Benchmarks: results/benchmarks.md
  - Design:
      - The flow: design/flow.md
      - The house and its rooms: design/house.md
      - The certificate: design/certificate.md
      - The fairness rules: design/fairness.md
      - The trust model of bundles: design/trust.md
