#!/usr/bin/env bash
# The entrypoint of a PrairieLearn external grader: grades /grade/student (the files the
# student submitted: phong.vert, phong.frag, ...) against the assignment and writes
# /grade/results/results.json (`shadepipe grade --format prairielearn`:
# examples/grading/README.md#prairielearn). The assignment is the question's
# tests/assignment.json (/grade/tests), else the course's
# serverFilesCourse/shadepipe/assignment.json (/grade/serverFilesCourse). Exit 0 whenever
# the results file was written, also when the submission could not be graded (then
# "gradable": false and a message saying why).
#
# Environment (defaults are PrairieLearn's layout; the tests lay it out in a temporary folder):
#   GRADE_ROOT            /grade
#   SHADEPIPE_ASSIGNMENT  the assignment file (default: found as above)
#   SHADEPIPE_SUBMISSION  $GRADE_ROOT/student
#   SHADEPIPE_RESULTS     $GRADE_ROOT/results/results.json
#   SHADEPIPE_BIN         shadepipe (from PATH)
#   SHADEPIPE_TIMEOUT_MS  deadline of one scene (default 10000)
#   SHADEPIPE_MEMORY_MB   address-space cap of each render worker (default 1024)
#   SHADEPIPE_JOBS        render workers (default 2)
set -uo pipefail

root=${GRADE_ROOT:-/grade}
assignment=${SHADEPIPE_ASSIGNMENT:-}
if [ -z "$assignment" ]; then
  assignment=$root/tests/assignment.json
  if [ ! -f "$assignment" ] && [ -f "$root/serverFilesCourse/shadepipe/assignment.json" ]; then
    assignment=$root/serverFilesCourse/shadepipe/assignment.json
  fi
fi
submission=${SHADEPIPE_SUBMISSION:-$root/student}
results=${SHADEPIPE_RESULTS:-$root/results/results.json}
shadepipe=${SHADEPIPE_BIN:-shadepipe}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$(dirname "$results")"
rm -f "$results"

# A missing assignment is not an error of the student's: shadepipe writes "gradable": false
# naming the file it could not read.
"$shadepipe" grade "$assignment" "$submission" --single -o "$work" -q \
  --format prairielearn="$results" \
  --timeout-ms "${SHADEPIPE_TIMEOUT_MS:-10000}" \
  --worker-memory-mb "${SHADEPIPE_MEMORY_MB:-1024}" \
  --jobs "${SHADEPIPE_JOBS:-2}"
status=$?

if [ ! -s "$results" ]; then
  printf '%s\n' "{\"gradable\": false, \"message\": \"The grader failed before it could grade this submission (shadepipe exit code $status). Please tell the course staff.\"}" >"$results"
  exit "$status"
fi
exit 0
