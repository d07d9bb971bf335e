# The documentation site: `make docs` (mkdocs build --strict, into site/); `make lint` builds it too.
# It builds offline: no plugin fetches anything, and the theme loads no web fonts.
site_name: langboot
site_description: A robot learns what words mean from its own manipulation experience (Salvi et al., IEEE TSMC-B 2012)
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false            # system fonts: the pages load nothing from the internet
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.suggest

# Scripts and the screenshot tool in docs/ are not pages.
exclude_docs: |
  *.py
not_in_nav: |
  SUMMARY.md

# The navigation is written by docs/gen_pages.py (SUMMARY.md): it lists the pages that
# exist in a fixed order and appends any other page, so a page that lands later joins the
# navigation without editing this file, and a listed page that is not there yet is skipped.
validation:
  nav:
    omitted_files: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
