# colcon's defaults for this workspace (colcon-defaults reads colcon_defaults.yaml in the
# current directory): the packages live in ../src, so a plain `colcon build`, `colcon test`,
# `colcon list` here finds them. The project's own set-up is scripts/setup.sh.
build:
  base-paths: ["../src"]
test:
  base-paths: ["../src"]
list:
  base-paths: ["../src"]
graph:
  base-paths: ["../src"]
info:
  base-paths: ["../src"]
