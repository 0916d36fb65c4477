site_name: SAQ — semi-active quarter-car lab
site_description: A ROS 2 Jazzy / Python lab for semi-active suspensions, after Rengarajan (1991)
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  font: false  # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy

# docs/hooks/generate.py builds the generated parts (CLI reference, laws, ROS interface,
# module map, benchmark results) from the code and from benchmarks/results/*.json at
# build time; nothing generated is committed as markdown.
hooks:
  - docs/hooks/generate.py

exclude_docs: |
  hooks/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Command line: cli.md
  - Control laws: laws.md
  - The semi-active bound: bound.md
  - Adding a law of a new kind: extending.md
  - ROS interface: ros-interface.md
  - Engines and accuracy: engines-and-accuracy.md
  - Validation against the thesis: validation.md
  - Performance: performance.md
  - Module map: modules.md
