site_name: clearance-env
site_description: >-
  Slider-crank mechanisms with a revolute clearance joint: Haines' flypast criterion and design chart,
  rigid and flexible clearance simulators, a Gymnasium design environment and baselines.
docs_dir: docs
strict: true
# with strict, a missing page, a broken link or a missing #anchor fails the build
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  _griffe/

theme:
  name: material
  font: false  # no web-font download: the site reads offline
  features:
    - navigation.sections
    - navigation.indexes
    - toc.follow
    - content.code.copy

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

# MathJax is loaded by the browser when a page is viewed; the build itself fetches nothing.
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            # reST habits of the docstrings read as Markdown (bracketed units, roles, '::')
            extensions:
              - docs/_griffe/docstring_text.py:DocstringText
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - Conventions: conventions.md
  - Reference scenario: reference-scenario.md
  - Models:
      - Nominal analysis: models/nominal.md
      - Any planar linkage: models/linkage.md
      - Flypasts and h-parameters: models/haines.md
      - Haines' chart: models/chart.md
      - Contact laws: models/contact.md
      - Rigid-link simulator: models/rigid.md
      - Flexible-link simulator: models/flexible.md
      - Flexible links of any linkage: models/flexible-linkage.md
  - Design problem: design-problem.md
  - Robust design: robust-design.md
  - Design command: design-cli.md
  - Balancing against contact: balancing.md
  - Environments: environments.md
  - Baselines: baselines.md
  - Evaluation protocol: evaluation-protocol.md
  - Dataset of logged trials: dataset.md
  - Distributed runs: distributed.md
  - Reading the outputs: outputs.md
  - Differences from the seed: seed-differences.md
  - Validation: validation.md
  - Command line: cli.md
  - API reference:
      - clearance_env.params: api/params.md
      - clearance_env.nominal: api/nominal.md
      - clearance_env.mechanism.description: api/mechanism.description.md
      - clearance_env.mechanism.factories: api/mechanism.factories.md
      - clearance_env.mechanism.compiled: api/mechanism.compiled.md
      - clearance_env.mechanism.general: api/mechanism.general.md
      - clearance_env.mechanism.four_bar: api/mechanism.four_bar.md
      - clearance_env.mechanism.analysis: api/mechanism.analysis.md
      - clearance_env.mechanism.kinds: api/mechanism.kinds.md
      - clearance_env.mechanism.kinds.slider_crank: api/mechanism.kinds.slider_crank.md
      - clearance_env.mechanism.kinds.four_bar: api/mechanism.kinds.four_bar.md
      - clearance_env.mechanism.kinds.inverted_slider_crank: api/mechanism.kinds.inverted_slider_crank.md
      - clearance_env.balancing: api/balancing.md
      - clearance_env.balance_design: api/balance_design.md
      - clearance_env.balance_front: api/balance_front.md
      - clearance_env.contact: api/contact.md
      - clearance_env.contact_laws: api/contact_laws.md
      - clearance_env.rewards: api/rewards.md
      - clearance_env.simulation.grid: api/simulation.grid.md
      - clearance_env.simulation.statistics: api/simulation.statistics.md
      - clearance_env.simulation.result: api/simulation.result.md
      - clearance_env.simulation.status: api/simulation.status.md
      - clearance_env.simulation.rootfind: api/simulation.rootfind.md
      - clearance_env.simulation.registry: api/simulation.registry.md
      - clearance_env.simulation.chunked: api/simulation.chunked.md
      - clearance_env.simulation.convergence: api/simulation.convergence.md
      - clearance_env.simulation.threads: api/simulation.threads.md
      - clearance_env.rigid: api/rigid.md
      - clearance_env.rigid_multi: api/rigid_multi.md
      - clearance_env.scan: api/scan.md
      - clearance_env.designs_file: api/designs_file.md
      - clearance_env.fem.element: api/fem.element.md
      - clearance_env.fem.mesh: api/fem.mesh.md
      - clearance_env.fem.assembly: api/fem.assembly.md
      - clearance_env.fem.reduction: api/fem.reduction.md
      - clearance_env.flexible: api/flexible.md
      - clearance_env.flexible_multi: api/flexible_multi.md
      - clearance_env.flexible_linkage: api/flexible_linkage.md
      - clearance_env.haines.hparams: api/haines.hparams.md
      - clearance_env.haines.compliant_criteria: api/haines.compliant_criteria.md
      - clearance_env.haines.search: api/haines.search.md
      - clearance_env.haines.flypast: api/haines.flypast.md
      - clearance_env.haines.chart_data: api/haines.chart_data.md
      - clearance_env.haines.chart_build: api/haines.chart_build.md
      - clearance_env.haines.surface: api/haines.surface.md
      - clearance_env.haines.verify: api/haines.verify.md
      - clearance_env.haines.compliant: api/haines.compliant.md
      - clearance_env.haines.compliant_chart: api/haines.compliant_chart.md
      - clearance_env.haines.flypast_simulation: api/haines.flypast_simulation.md
      - clearance_env.haines.direct_flypast: api/haines.direct_flypast.md
      - clearance_env.haines.flypast_margin: api/haines.flypast_margin.md
      - clearance_env.haines.validity: api/haines.validity.md
      - clearance_env.haines.validity_report: api/haines.validity_report.md
      - clearance_env.haines.per_joint: api/haines.per_joint.md
      - clearance_env.design: api/design.md
      - clearance_env.optimize: api/optimize.md
      - clearance_env.robust: api/robust.md
      - clearance_env.robust.chart: api/robust.chart.md
      - clearance_env.robust.campbell: api/robust.campbell.md
      - clearance_env.robust.config: api/robust.config.md
      - clearance_env.robust.envelope: api/robust.envelope.md
      - clearance_env.robust.mechanism_file: api/robust.mechanism_file.md
      - clearance_env.robust.methods: api/robust.methods.md
      - clearance_env.robust.reward: api/robust.reward.md
      - clearance_env.robust.verify: api/robust.verify.md
      - clearance_env.robust.cost: api/robust.cost.md
      - clearance_env.envs: api/envs.md
      - clearance_env.envs.slider_crank: api/envs.slider_crank.md
      - clearance_env.envs.conditions: api/envs.conditions.md
      - clearance_env.envs.trials: api/envs.trials.md
      - clearance_env.envs.vector: api/envs.vector.md
      - clearance_env.envs.sequential: api/envs.sequential.md
      - clearance_env.envs.sb3: api/envs.sb3.md
      - clearance_env.sweep: api/sweep.md
      - clearance_env.sweep.executors: api/sweep.executors.md
      - clearance_env.render: api/render.md
      - clearance_env.reproduce: api/reproduce.md
