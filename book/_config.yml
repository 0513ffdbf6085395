# Jupyter Book configuration of heli-book.
# Built from the repository root (see book/build.py, which `make book` runs):
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book -W
# All paths below are relative to the repository root (the Sphinx source folder).
title: "The Laboratory Helicopter: Modeling and Flatness-Based Control"
author: "The heli-book authors"
copyright: "2026"
logo: ""

# Only the pages listed in book/_toc.yml are part of the book; never look into the
# environment, build outputs, tests or caches.
only_build_toc_files: true
exclude_patterns:
  - .venv
  - "**/.venv"
  - .git
  - book/_build
  - "**/_build"
  - build
  - tests
  - bench
  - heli_lib
  - runs
  - "**/node_modules"
  - "**/.cache"
  - ".jupyter_cache"
  - "**/.ipynb_checkpoints"
  - .pytest_cache
  - "**/.pytest_cache"
  - .ci
  - README.md
  # Opened in JupyterLab, a chapter is paired with a .ipynb beside it (chapters/jupytext.toml);
  # the book builds from the .md sources only. exercises/ holds the students' own copies.
  - "chapters/*.ipynb"
  - "chapters/exercises/*.ipynb"
  - exercises

execute:
  # Re-execute a notebook only when its code changed; the cache lives beside the build.
  execute_notebooks: cache
  cache: book/_build/.jupyter_cache
  timeout: 300
  allow_errors: false
  raise_on_error: true
  stderr_output: show
  exclude_patterns:
    - "**/_build/**"

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - substitution

bibtex_bibfiles:
  - book/references.bib

html:
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  comments:
    hypothesis: false
    utterances: false

# No Binder, JupyterHub, Colab or Thebe: the rendered book must work without internet.
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

latex:
  latex_engine: xelatex

sphinx:
  extra_extensions:
    - sphinx_exercise
    - sphinx_proof
  local_extensions:
    notebook_download: _ext
    offline_mathjax: _ext
    api_links: _ext
  config:
    # The full extension list (replacing Jupyter Book's defaults) leaves out sphinx_thebe,
    # which references a remote script, and intersphinx: the book builds and runs offline.
    # sphinx_comments stays (Jupyter Book always passes its setting); comments are off.
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx_design
      - sphinx_book_theme
      - sphinxcontrib.bibtex
      - sphinx_exercise
      - sphinx_proof
      - notebook_download
      - offline_mathjax
      # The API reference (book/api/): autodoc imports heli_lib, numpydoc renders its
      # docstrings, api_links makes heli_lib names in the text links to it.
      - sphinx.ext.autodoc
      - numpydoc
      - api_links
    # MathJax 3 is vendored into book/_build/vendor/mathjax (no CDN) by book/build.py and,
    # for a plain jupyter-book build, by the offline_mathjax extension.
    mathjax_path: mathjax/tex-chtml.js
    html_static_path:
      - book/_build/vendor
    autodoc_member_order: bysource
    numpydoc_show_class_members: false
    numpydoc_class_members_toctree: false
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    numfig: true
    suppress_warnings:
      - myst.domains
    # pydata-sphinx-theme reads the colour mode from the page context; empty is an error.
    html_context:
      default_mode: light
    html_theme_options:
      use_download_button: true
      use_fullscreen_button: true
      use_repository_button: false
      search_bar_text: "Search this book..."
