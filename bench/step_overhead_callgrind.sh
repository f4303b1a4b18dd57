#!/usr/bin/env bash
# The step overhead in instructions, free of the machine's load: for every
# fixed-step kernel on helix and hybrid_flip, callgrind's instructions per
# step (quadbench_profile_field --step, bench::StepProbe as the Step/
# benchmarks take it) against stages × instructions per whole field
# evaluation (quadbench_profile_field, the VectorField/ state: issue 9's
# definition), and against the evaluations the step makes: every stage,
# the end evaluation included, is tangent-only (FieldContext::operator() and
# evaluate_into: the controller skips what only output columns read, which
# the driver completes at the end of a step only where it writes a row with
# derived columns there; quadbench_profile_field --stage; the probe counts
# any whole ones), so a
# cheaper stage shows as a smaller first ratio, not as less plumbing — the
# second ratio is the plumbing's.  The last column takes (from the second)
# the method's own SO(3) exponentials (each R·exp(û) at the instructions
# of quadbench_profile_field --exp): what is left is the step's plumbing and
# the rest of the method's algebra (dexpinv, projection, Newton, quaternion
# update).  cg3 and cf4 apply their products of exponentials through unit
# quaternions (lie::right_multiply), which costs less than R·exp(û) per
# factor, so for them the last column takes out too much: it is a lower
# bound on what is left.  Needs valgrind.
#   bash bench/step_overhead_callgrind.sh            # ~1 min
#   PF=path/to/quadbench_profile_field N=2000 bash bench/step_overhead_callgrind.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PF=${PF:-build/release/bench/quadbench_profile_field}
N=${N:-500}
e=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='exp_loop*' $PF --exp $N 2>&1 | awk '/Collected/{print $4}')
echo "R·exp(û): $((e / N)) instructions"
for sc in helix hybrid_flip; do
  f=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='hot_loop*' $PF $sc $N 2>&1 | awk '/Collected/{print $4}')
  g=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='stage_loop*' $PF --stage $sc $N 2>&1 | awk '/Collected/{print $4}')
  echo "$sc: whole evaluation $((f / N)) instructions, stage evaluation (tangent only) $((g / N))"
  for m in $(build/release/src/quadbench list 2>/dev/null | sed -n 's/^  \([a-z0-9-]*\)  \[.*fixed step.*/\1/p'); do
    out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='step_loop*' $PF --step $sc $m $N 2>&1)
    s=$(echo "$out" | awk '/Collected/{print $4}')
    st=$(echo "$out" | sed -n 's/.* \([0-9.]*\) field evaluations each.*/\1/p')
    wh=$(echo "$out" | sed -n 's/.* \([0-9.]*\) of them whole.*/\1/p')
    ex=$(echo "$out" | sed -n 's/.* \([0-9.]*\) exponentials each/\1/p')
    python3 -c "f=$f/$N; g=$g/$N; s=$s/$N; st=$st; wh=$wh; ex=$ex; e=$e/$N; made=(st-wh)*g+wh*f; print(f'$sc $m: step {s:.0f} instr, stages {st:g}, over stages x whole field {100*(s/(st*f)-1):+.1f} %, over the evaluations made {100*(s/made-1):+.1f} %, {ex:g} exponentials, without them {100*((s-ex*e)/made-1):+.1f} %')"
  done
done
