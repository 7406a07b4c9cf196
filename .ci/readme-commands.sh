#!/usr/bin/env bash
# Runs the README's two commands verbatim, taken from the README itself (section "The two
# commands": the first indented command runs the mission, the second the tests), so the
# README and CI cannot drift. Then checks that the main job's results are whole.
#   bash .ci/readme-commands.sh mission   # the first command, then the results check
#   bash .ci/readme-commands.sh tests     # the second command
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:?usage: readme-commands.sh mission|tests}
mapfile -t cmds < <(awk '/^## The two commands/{on=1; next} /^## /{on=0} on && /^    [^ ]/{sub(/^    /, ""); print}' README.md)
if [ "${#cmds[@]}" -ne 2 ]; then
  echo "readme-commands: expected 2 indented commands under '## The two commands' in README.md, found ${#cmds[@]}" >&2
  printf '  %s\n' "${cmds[@]}" >&2
  exit 1
fi
case "$which" in
  mission) cmd=${cmds[0]} ;;
  tests) cmd=${cmds[1]} ;;
  *) echo "readme-commands: mission or tests" >&2; exit 2 ;;
esac
echo "README command: $cmd"
if [ "$which" = mission ]; then
  rm -rf results
fi
bash -c "$cmd"
if [ "$which" = mission ]; then
  # Whole: the completion marker, every file, a trace with one row per 1 ms step of the 25 s
  # mission, and a summary that says complete with every claim evaluated and passed.
  for f in COMPLETE summary.json trace.csv fig2_task.png fig3_joints.png fig4_force_torques.png fig5_errors.png fig6_grasp.png; do
    [ -s "results/$f" ] || { echo "readme-commands: results/$f missing or empty" >&2; exit 1; }
  done
  [ ! -e results/INCOMPLETE ] || { echo "readme-commands: results marked INCOMPLETE" >&2; exit 1; }
  rows=$(($(wc -l < results/trace.csv) - 1))
  [ "$rows" -eq 25001 ] || { echo "readme-commands: trace.csv has $rows rows, expected 25001" >&2; exit 1; }
  python3 - <<'PY'
import json, sys
s = json.load(open("results/summary.json"))
assert s["run"]["status"] == "complete", s["run"]
bad = [c["claim"] for c in s["claims"] if c.get("pass") is not True]
if bad:
    sys.exit("readme-commands: claims not passed: %s" % bad)
print("readme-commands: results complete, %d claims passed, %d trace rows" % (len(s["claims"]), s["run"]["steps_flown"]))
PY
fi
