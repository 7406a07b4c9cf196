#!/usr/bin/env bash
# The campaign as a real Slurm job array on a one-node cluster (../shared/docs/slurm-local.md):
# installs and starts Slurm when absent, submits the smoke campaign as a 4-task array,
# merges the shards and compares the summary with the unsharded run byte for byte.
# Stops only the daemons it started (by pid). Usage (as root): bash .ci/slurm-campaign.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
CONFIG=sim-host/campaigns/smoke.toml
WORK=${WORK:-$(mktemp -d /tmp/slurm-campaign.XXXXXX)}
SIM=$ROOT/target/release/sim-host
[ -x "$SIM" ] || cargo build --release -p sim-host
started=()
cleanup() {
  if [ ${#started[@]} -gt 0 ]; then
    scontrol shutdown >/dev/null 2>&1 || true
    [ -f /run/munge/munged.pid ] && [[ " ${started[*]} " == *" munged "* ]] && kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
  fi
}
trap cleanup EXIT
if ! command -v sbatch >/dev/null; then
  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge
fi
if ! sinfo >/dev/null 2>&1; then
  H=$(hostname)
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
  cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$H CPUs=$(nproc) RealMemory=16000 State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
  if [ ! -f /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key
  fi
  chown munge:munge /run/munge
  if [ ! -S /run/munge/munge.socket.2 ]; then su -s /bin/sh munge -c /usr/sbin/munged; started+=(munged); fi
  /usr/sbin/slurmctld; sleep 1; /usr/sbin/slurmd; sleep 3
  started+=(slurm)
fi
sinfo
echo "unsharded run"
"$SIM" campaign --config "$CONFIG" --jobs 1 --quiet --out "$WORK/whole" | tail -3
echo "job array of 4 shards"
cd "$WORK"
sbatch --wait --array=0-3 --output="$WORK/slurm-%A_%a.out" \
  --export=ALL,CONFIG="$ROOT/$CONFIG",OUT="$WORK/shards",SIM="$SIM" \
  "$ROOT/sim-host/campaigns/paper-dispersions.sbatch"
cat "$WORK"/slurm-*.out
"$SIM" campaign merge "$WORK"/shards/shard-* --out "$WORK/merged" | tail -2
cmp "$WORK/whole/summary.json" "$WORK/merged/summary.json"
cmp "$WORK/whole/runs.csv" "$WORK/merged/runs.csv"
echo "slurm array: merged summary.json and runs.csv identical to the unsharded run"
