#!/usr/bin/env bash
# Starts a one-node Slurm cluster on this machine (Debian's slurm-wlm and
# munge, slurmctld + slurmd on localhost), runs a 4-shard mkpmap through
# submit.sh (job array + dependent merge), then a 4-shard cube render
# (render-array.sbatch + merge-render.sbatch), and checks that the joined
# map and the merged outputs have the same bytes as one process. Not part of `cargo test`: it needs
# root for the packages and takes about 2 minutes after the build.
#   bash deploy/slurm/test-local-cluster.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bash "$root/scripts/setup-system.sh" slurm-wlm munge
cargo build --release --manifest-path "$root/Cargo.toml" >/dev/null
export SLOWLIGHT="$root/target/release/slowlight"

work=$(mktemp -d /tmp/slowlight-slurm.XXXXXX)
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
mkdir -p "$work/state" "$work/spool" "$work/log"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=slowlight-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

# munge needs a key and its daemon; slurm its two daemons.
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge && dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
pgrep -x munged >/dev/null || su -s /bin/sh munge -c munged 2>/dev/null || munged --force
cleanup() {
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
}
trap cleanup EXIT
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
  sleep 1
done
sinfo

cd "$work"
cp "$root/examples/cornell/cornell.rad" .
args=(cornell.tpm 400k 2.99792458e11 -apr 5 cornell.rad)
merge=$(bash "$root/deploy/slurm/submit.sh" 4 "${args[@]}")
echo "submitted; merge job $merge"
for _ in $(seq 600); do
  state=$(scontrol show job "$merge" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  case "$state" in
    COMPLETED) break ;;
    FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) echo "merge job $state"; cat slowlight-*.log; exit 1 ;;
  esac
  sleep 1
done
[ "$state" = COMPLETED ] || { echo "merge job did not finish (state $state)"; exit 1; }

mkdir one && (cd one && cp ../cornell.rad . && "$SLOWLIGHT" --threads "$cpus" mkpmap -fo+ -apt "${args[@]}" 2>/dev/null)
# The map records its command line; one process ran the same one.
cmp one/cornell.tpm cornell.tpm && echo "slurm: 4 shards joined = one process, byte for byte ($(stat -c %s cornell.tpm) bytes)"

wait_for() {
  local job=$1 state=""
  for _ in $(seq 600); do
    state=$(scontrol show job "$job" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    case "$state" in
      COMPLETED) return 0 ;;
      FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) echo "job $job $state"; cat slowlight-*.log; return 1 ;;
    esac
    sleep 1
  done
  echo "job $job did not finish (state $state)"
  return 1
}
cp "$root/examples/cornell/cornell.vf" .
render=(cornell.tpm cornell.rad -vf cornell.vf -x 96 -y 96 --times 0..10ns:40 -N 200 -o cube.npy -o sheet.png)
array=$(sbatch --parsable --export=ALL --array=0-3 "$root/deploy/slurm/render-array.sbatch" "${render[@]}")
merge=$(sbatch --parsable --export=ALL --dependency=afterok:"${array%%;*}" "$root/deploy/slurm/merge-render.sbatch" cube.npy 4)
wait_for "$merge"
(cd one && cp ../cornell.vf . && "$SLOWLIGHT" --threads "$cpus" render ../cornell.tpm cornell.rad -vf cornell.vf -x 96 -y 96 --times 0..10ns:40 -N 200 -o cube.npy -o sheet.png 2>/dev/null)
cmp one/cube.npy cube.npy && cmp one/sheet.png sheet.png && echo "slurm: 4 render shards merged = one render, byte for byte (cube.npy, sheet.png)"
