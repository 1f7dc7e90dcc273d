#!/usr/bin/env bash
# Time to solution of endoplan against the optimiser a user would pick instead, CasADi 3.8 + IPOPT
# JIT-compiled (benches/peers/casadi_ipopt.py: min ½|λ|² s.t. K(λ) = y_d on the paper's problem,
# the same RK4 and basis as endoplan, with the exact or the limited-memory Hessian; --pole-free adds
# 0.05 ≤ q4 ≤ π − 0.05 at every node), solving to ‖e‖ ≤ 1e-8, in one run, alternating the
# settings, with medians of REPS repetitions. Both report the solve's wall time without start-up
# (endoplan's wall_time_s, IPOPT's solve_s after graph building and JIT compilation).
#
#   bash benches/vs_ipopt.sh              # N = 1000, REPS = 5
#   N=500 REPS=7 bash benches/vs_ipopt.sh
#   ENDOPLAN_BIN=target/release/endoplan bash benches/vs_ipopt.sh    # a binary built elsewhere
#   PEER=/path/to/other_peer.py bash benches/vs_ipopt.sh   # another peer with the same flags and JSON
#
# Needs: the Rust toolchain, python3 with venv; installs benches/peers/requirements.txt
# (casadi==3.8.2, numpy) into .venv-casadi. The JIT compiles IPOPT's exact-Hessian functions for
# about 30 s per run (not timed), so REPS = 5 takes about 10 minutes here.
set -euo pipefail
cd "$(dirname "$0")/.."
PEER=${PEER:-benches/peers/casadi_ipopt.py}
VENV=${CASADI_VENV:-.venv-casadi}
N=${N:-1000}
REPS=${REPS:-5}
if [[ ! -x $VENV/bin/python ]] || ! "$VENV/bin/python" -c "import casadi" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet -r benches/peers/requirements.txt
fi
# ENDOPLAN_BIN times a binary built elsewhere (another profile, another commit) instead of building.
if [[ -n ${ENDOPLAN_BIN:-} ]]; then
  BIN=$ENDOPLAN_BIN
else
  cargo build --quiet -p endoplan
  # The workspace builds into ./target (or CARGO_TARGET_DIR), whichever crate the binary is in.
  BIN=${CARGO_TARGET_DIR:-target}/debug/endoplan
fi
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

# name | kind | arguments
SETTINGS=(
  "endoplan pinv adaptive|ours|--algorithm pinv --theta-step adaptive"
  "endoplan pinv adaptive:0.1|ours|--algorithm pinv --theta-step adaptive:0.1"
  "endoplan pinv fixed γ=0.02|ours|--algorithm pinv"
  "endoplan pinv+guard adaptive|ours|--algorithm pinv+guard --theta-step adaptive"
  "endoplan dc+guard adaptive|ours|--algorithm dc+guard --theta-step adaptive"
  "endoplan pinv+guard fixed γ=0.02|ours|--algorithm pinv+guard"
  "IPOPT exact|peer|"
  "IPOPT limited-memory|peer|--lbfgs"
  "IPOPT exact, pole-free|peer|--pole-free"
  "IPOPT limited-memory, pole-free|peer|--pole-free --lbfgs"
)
ours() { # args... → "ms evaluations final_error crossings iterates_crossing"
  "$BIN" --no-record --json --tol 1e-8 --steps "$N" "$@" | python3 -c '
import json, sys
r = json.load(sys.stdin)["runs"][0]
print(1e3 * r["wall_time_s"], r["k_evaluations"], r["final_error"], len(r["crossings"]), r["iterates_crossing"])'
}
peer() { # args... → "ms iterations final_error crossings -"
  # The document is the last line (a peer may print IPOPT's banner first).
  "$VENV/bin/python" "$PEER" --N "$N" --jit "$@" | tail -n 1 | python3 -c '
import json, sys
d = json.load(sys.stdin)
status, err = d.get("status"), d["final_error"]
if not d.get("success", True) or err > 1e-8:
    print(f"warning: IPOPT {sys.argv[1:]}: {status}, final error {err:.1e}", file=sys.stderr)
print(1e3 * d["solve_s"], d["ipopt_iterations"], d["final_error"], d["crossings"], "-")' "$@"
}
for rep in $(seq "$REPS"); do
  for i in "${!SETTINGS[@]}"; do
    IFS='|' read -r _ kind args <<<"${SETTINGS[$i]}"
    # shellcheck disable=SC2086
    "$kind" $args >>"$OUT/$i"
  done
done
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
printf 'N = %s, ‖e‖ ≤ 1e-8, medians of %s\n' "$N" "$REPS"
printf '%-34s %10s %12s %10s %10s %10s\n' setting "ms" "evals/its" "‖e‖" crossings "it. cross"
for i in "${!SETTINGS[@]}"; do
  IFS='|' read -r name _ _ <<<"${SETTINGS[$i]}"
  m=$(cut -d' ' -f1 "$OUT/$i" | median)
  read -r _ its err cr ic <"$OUT/$i"
  printf '%-34s %10.2f %12s %10.2e %10s %10s\n' "$name" "$m" "$its" "$err" "$cr" "$ic"
  echo "$m" >"$OUT/m$i"
done
ratio() { python3 -c "print(f'{min($2, $3) / $1:.1f}')"; }
m() { cat "$OUT/m$1"; }
printf '\nIPOPT (faster setting) / endoplan:\n'
# adaptive:0.1 is a solution rather than the resolved flow: its end point lies on the solution set
# (‖e‖ ≤ 1e-8 like the others), but the path to it is followed with 10 % local errors.
printf '  free:      pinv adaptive %s×, pinv adaptive:0.1 %s×, pinv fixed %s×\n' \
  "$(ratio "$(m 0)" "$(m 6)" "$(m 7)")" "$(ratio "$(m 1)" "$(m 6)" "$(m 7)")" "$(ratio "$(m 2)" "$(m 6)" "$(m 7)")"
printf '  pole-free: pinv+guard adaptive %s×, dc+guard adaptive %s×, pinv+guard fixed %s×\n' \
  "$(ratio "$(m 3)" "$(m 8)" "$(m 9)")" "$(ratio "$(m 4)" "$(m 8)" "$(m 9)")" "$(ratio "$(m 5)" "$(m 8)" "$(m 9)")"
