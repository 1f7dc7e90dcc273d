#!/usr/bin/env bash
# Per-iteration time of endoplan's pinv-euclidean run against the speed peer, CasADi 3.8 JIT-compiled
# at -O3 (benches/peers/casadi_pinv.py: the same problem, basis, RK4 and step, the RK4 step rolled
# with mapaccum, J by CasADi's AD), measured in one run at the same N, alternating the two, with
# medians of REPS repetitions. Both report wall time / iterations of the whole solve, and both
# iteration counts are printed: they must agree (a mismatch is flagged, and the script exits 1).
#
#   bash benches/vs_casadi.sh            # N = 500 and 1000, REPS = 5
#   NS="250 500 1000 2000" REPS=7 bash benches/vs_casadi.sh
#   ENDOPLAN_BIN=target/release/endoplan bash benches/vs_casadi.sh    # a binary built elsewhere
#   PEER=/path/to/other_peer.py bash benches/vs_casadi.sh   # another peer with the same flags and JSON
#
# Needs: the Rust toolchain, python3 with venv; installs benches/peers/requirements.txt
# (casadi==3.8.2, numpy) into .venv-casadi.
set -euo pipefail
cd "$(dirname "$0")/.."
PEER=${PEER:-benches/peers/casadi_pinv.py}
VENV=${CASADI_VENV:-.venv-casadi}
NS=${NS:-"500 1000"}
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
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
printf '%6s %12s %14s %12s %10s %10s\n' N "endoplan ms" "casadi jit ms" ratio "it (ours)" "it (peer)"
mismatch=0
for n in $NS; do
  ours=() peer=() it_ours="" it_peer=""
  for _ in $(seq "$REPS"); do
    doc=$("$BIN" --no-record --json --algorithm pinv-euclidean --steps "$n")
    ours+=("$(python3 -c 'import json,sys; r=json.load(sys.stdin)["runs"][0]; print(1e3*r["wall_time_s"]/max(r["iterations"],1), r["iterations"])' <<<"$doc")")
    out=$("$VENV/bin/python" "$PEER" --N "$n" --mode jit)
    peer+=("$(python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["per_iteration_ms"], d["iterations"])' <<<"$out")")
  done
  m_ours=$(printf '%s\n' "${ours[@]}" | cut -d' ' -f1 | median)
  m_peer=$(printf '%s\n' "${peer[@]}" | cut -d' ' -f1 | median)
  it_ours=$(printf '%s\n' "${ours[@]}" | head -1 | cut -d' ' -f2)
  it_peer=$(printf '%s\n' "${peer[@]}" | head -1 | cut -d' ' -f2)
  flag=""
  if [[ $it_ours != "$it_peer" ]]; then flag="  <- iteration counts differ: not the same problem"; mismatch=1; fi
  printf '%6s %12.4f %14.4f %11.1f× %10s %10s%s\n' "$n" "$m_ours" "$m_peer" "$(python3 -c "print($m_peer/$m_ours)")" "$it_ours" "$it_peer" "$flag"
done
exit "$mismatch"
