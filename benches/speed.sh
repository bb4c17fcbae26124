#!/usr/bin/env bash
# Interleaved wall-clock benchmark of two builds on one scene (a quiet machine is best; the
# runs alternate so that load drifts hit both alike). Prints every run and the medians.
#
#   benches/speed.sh OLD_BIN OLD_SCENE NEW_BIN NEW_SCENE TRIALS THREADS [REPS=3]
#
# Each run is `BIN run --scene SCENE --trials TRIALS --threads THREADS --quiet` under
# /usr/bin/time -v (wall time, peak RSS); trials/s = TRIALS / wall.
set -euo pipefail
[ $# -ge 6 ] || { sed -n 2,9p "$0"; exit 2; }
old_bin=$1 old_scene=$2 new_bin=$3 new_scene=$4 trials=$5 threads=$6 reps=${7:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
one() { # label bin scene -> "wall rss_kb"
  /usr/bin/time -v "$2" run --scene "$3" --trials "$trials" --threads "$threads" \
    --out "$tmp/run-$1" --force --quiet >/dev/null 2>"$tmp/time"
  local wall rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$tmp/time")
  rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp/time")
  echo "$wall $rss"
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
: >"$tmp/old" ; : >"$tmp/new"
for r in $(seq 1 "$reps"); do
  for side in old new; do
    if [ $side = old ]; then res=$(one old "$old_bin" "$old_scene"); else res=$(one new "$new_bin" "$new_scene"); fi
    set -- $res
    echo "$1 $2" >>"$tmp/$side"
    printf '%s run %d: %.2f s, %.1f trials/s, peak RSS %.1f MB\n' "$side" "$r" "$1" \
      "$(echo "$trials / $1" | bc -l)" "$(echo "$2 / 1024" | bc -l)"
  done
done
for side in old new; do
  w=$(cut -d' ' -f1 "$tmp/$side" | median)
  printf '%s median: %.2f s, %.1f trials/s\n' "$side" "$w" "$(echo "$trials / $w" | bc -l)"
done
wo=$(cut -d' ' -f1 "$tmp/old" | median); wn=$(cut -d' ' -f1 "$tmp/new" | median)
printf 'speed-up (median wall old / new): %.2fx\n' "$(echo "$wo / $wn" | bc -l)"
