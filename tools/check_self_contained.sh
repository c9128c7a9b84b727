#!/usr/bin/env bash
# The project explains itself: no file in it may point at notes that live
# outside the repository (the steering notes on the mathematics and on
# style beside it, or a ../shared folder), which whoever clones the project does not have. The
# formulas are in docs/theory.md, the code's map and habits in
# docs/design.md; cite those.
#
#   bash tools/check_self_contained.sh [SOURCE_DIR]
#
# Searches every file git tracks, and every new file it does not ignore, in
# the working tree (binary files skipped; without git, every file outside
# .git and build folders). Prints each offending line as FILE:LINE:TEXT and
# exits 1 when there is one, 0 when there is none. ctest runs it as
# unit.SelfContained (tests/CMakeLists.txt).
set -euo pipefail

root=${1:-"$(dirname "$0")/.."}
cd "$root"
self=tools/check_self_contained.sh

# Those notes' file names (math, style; ".md") as names of their own (not
# a name that merely ends so), a path
# through ../shared (not ../shared_types.h), or the absolute folders.
pattern='(^|[^[:alnum:]_-])(math|style)\.md|\.\./shared([^_[:alnum:]]|$)|/work/shared|shared/(docs|seed)/'

status=0
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  git grep --untracked -n -I -i -E -e "$pattern" -- . ":(exclude)$self" || status=$?
else
  grep -r -n -I -i -E --exclude-dir=.git --exclude-dir='build*' --exclude=check_self_contained.sh \
    -e "$pattern" . || status=$?
fi

case $status in
  0)
    echo "$self: the lines above point outside the repository; cite docs/theory.md" \
      "(formulas) or docs/design.md (the code's map and habits) instead" >&2
    exit 1
    ;;
  1) exit 0 ;;  # no match
  *)
    echo "$self: the search itself failed (status $status)" >&2
    exit 2
    ;;
esac
