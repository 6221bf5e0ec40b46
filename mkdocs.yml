site_name: pmstiff
site_description: Elastostatic stiffness of parallel manipulators on Pinocchio
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Description format: format.md
  - Compliances: compliance.md
  - Loads and limit loads: loads.md
  - The machine at work: path.md
  - Finite elements: fea.md
  - The model from measurements: identify.md
  - Gallery: gallery.md
  - API:
      - Mechanism: api/mechanism.md
      - Gallery: api/gallery.md
      - Finite elements: api/fea.md
      - Exploration: api/explore.md
      - The paper's machine: api/upr_pru.md
      - Errors: api/errors.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false    # "z, beta, gamma: ..." documents three parameters at once
              warn_missing_types: false     # the types are in the signatures or the text
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
