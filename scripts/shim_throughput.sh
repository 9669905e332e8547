#!/bin/bash
# The passthrough's throughput beside stock Embree under the `viewer`
# tutorial, two builds of the shim side by side: interleaved rounds of
# stock, then each build plain (no report) and counting (RSA_REPORT), the
# fastest frame of each run, ratios to the round's stock run.
#   scripts/shim_throughput.sh MESH.obj OLD.so NEW.so [ROUNDS]
set -euo pipefail
V="viewer -i $1 --vp 0 0 3 --vi 0 0 0 --size 512 512 --threads 1 --benchmark 4 20"
OLD=$2
NEW=$3
for r in $(seq "${4:-6}"); do
  s=$($V 2>&1 | awk '/MRAYPS_MAX/{print $2}')
  for which in old new; do
    lib=$([ $which = old ] && echo $OLD || echo $NEW)
    p=$(LD_PRELOAD=$lib RSA_ACCEL=embree $V 2>&1 | awk '/MRAYPS_MAX/{print $2}')
    c=$(LD_PRELOAD=$lib RSA_ACCEL=embree RSA_REPORT="$(mktemp -u)".json $V 2>&1 | awk '/MRAYPS_MAX/{print $2}')
    echo "$r $which stock=$s plain=$p count=$c" | awk '{split($3,a,"=");split($4,b,"=");split($5,c,"="); printf "%s %s stock %s plain/stock %.3f count/stock %.3f\n",$1,$2,a[2],b[2]/a[2],c[2]/a[2]}'
  done
done
