#!/usr/bin/env bash
# Issue 19, time to the answer: a small map's wall time with two source trees side by side,
# each with its own fresh XLA cache, first cold (empty cache) and then warm (twice), old and
# new alternating, pinned to one core (docs/engine_notes.md, "Time to the answer").
#   bash sweeps/time_to_answer_ab.sh OLD_TREE NEW_TREE [CORE]
# OLD_TREE, NEW_TREE: checkouts of jaxdem (e.g. `git worktree add /tmp/old <commit>`); the
# `python` on PATH must have jaxdem's dependencies. Prints one line per run.
set -euo pipefail
old=$1 new=$2 core=${3:-0}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # tag tree
  local t0 t1 rc=0
  t0=$(date +%s.%N)
  JAXDEM_CACHE="$work/cache_$1" PYTHONPATH="$2" taskset -c "$core" python -m jaxdem.cli.main \
    sweep brazilian --dim 2 --beta 0.015,inf --diameter-mm 40,80 --seeds 1 --loading thesis \
    --assembly-dir "$work/disks" --out "$work/$1_$(date +%s%N).nc" > /dev/null 2>&1 || rc=$?
  t1=$(date +%s.%N)
  echo "$1 $3 rc=$rc wall_s=$(python -c "print(round($t1 - $t0, 1))")"
}
for pass in cold warm warm; do
  run old "$old" "$pass"
  run new "$new" "$pass"
done
