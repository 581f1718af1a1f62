#!/usr/bin/env bash
# The workflow on a real SLURM: a one-node cluster (munged, slurmctld, slurmd)
# on localhost, the smoke workflow submitted through profiles/slurm exactly as
# shipped, and its results compared with a local run of the same workflow.
#
#   .ci/slurm_test.sh [PYTHON]        # PYTHON: interpreter with fibrenet (default .venv/bin/python)
#
# Installs Debian's slurm-wlm and munge with apt-get if they are missing (needs
# root). Everything it creates (keys, sockets, spool, state, the workflow copy)
# lives in one temporary folder; the daemons it started are stopped by PID on
# exit, whatever the outcome. Exits non-zero if any job fails or any result
# differs from the local run by more than 1e-12 (relative to its scale).
#
# The only options given on top of the profile are for this test cluster:
#   --slurm-status-command squeue   it has no accounting daemon (no sacct)
# Partition, runtime, memory and CPUs come from the profile and the config.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
PYTHON=${1:-$REPO/.venv/bin/python}
PYTHON=$(cd "$(dirname "$PYTHON")" && pwd)/$(basename "$PYTHON")
START=$(date +%s)

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
        || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
    echo "slurm_test: installing slurm-wlm and munge (apt-get)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q slurm-wlm munge >/dev/null \
        || { apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm munge >/dev/null; }
fi

TMP=$(mktemp -d /tmp/fibrenet-slurm.XXXXXX)
chmod 755 "$TMP"
PIDS=()
cleanup() {
    local status=$?
    local pid i
    # slurmd, slurmctld, then munged: the reverse of the start order
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
        pid=${PIDS[i]}
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${PIDS[@]}"; do
        wait "$pid" 2>/dev/null || true
    done
    if [ -n "${LINKED_CONF:-}" ]; then
        rm -f "$SYSTEM_CONF"
    fi
    if [ "$status" -ne 0 ]; then
        echo "slurm_test: FAILED (status $status); daemon logs:" >&2
        tail -n 20 "$TMP"/*.log >&2 2>/dev/null || true
        echo "slurm_test: kept $TMP for inspection" >&2
    else
        rm -rf "$TMP"
    fi
    exit "$status"
}
trap cleanup EXIT

NODE=$(hostname -s)
CTLD_PORT=$((6817 + RANDOM % 1000 * 2))
CPUS=$(nproc)
MEM_MB=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
mkdir -p "$TMP/spool" "$TMP/state" "$TMP/munge"
chmod 700 "$TMP/munge"

# munge: a fresh key and a private socket
dd if=/dev/urandom of="$TMP/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$TMP/munge/munge.key"
munged -F --force --key-file="$TMP/munge/munge.key" --socket="$TMP/munge/munge.socket" \
    --pid-file="$TMP/munge/munged.pid" --seed-file="$TMP/munge/munged.seed" \
    --log-file="$TMP/munged.log" 2>>"$TMP/munged.log" &
PIDS+=($!)

cat > "$TMP/slurm.conf" <<EOF
ClusterName=fibrenet-ci
SlurmctldHost=$NODE
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$TMP/munge/munge.socket
SlurmctldPort=$CTLD_PORT
SlurmdPort=$((6818 + RANDOM % 1000 * 2))
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
SchedulerType=sched/backfill
NodeName=$NODE CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=60 State=UP
EOF
export SLURM_CONF=$TMP/slurm.conf
# The SLURM executor plugin strips SLURM_* variables (SLURM_CONF too) from the
# job's environment before the job step's srun, which then reads the default
# /etc/slurm/slurm.conf: link it to this cluster's file for the duration of the
# test (never over an existing configuration: that machine has a real cluster).
SYSTEM_CONF=/etc/slurm/slurm.conf
if [ -e "$SYSTEM_CONF" ] || [ -L "$SYSTEM_CONF" ]; then
    echo "slurm_test: $SYSTEM_CONF exists: this machine has its own SLURM; run on one without" >&2
    exit 1
fi
mkdir -p /etc/slurm
ln -s "$SLURM_CONF" "$SYSTEM_CONF"
LINKED_CONF=1

# wait for munged's socket before the slurm daemons authenticate through it
for _ in $(seq 50); do [ -S "$TMP/munge/munge.socket" ] && break; sleep 0.1; done
slurmctld -D -i >>"$TMP/slurmctld.log" 2>&1 &
PIDS+=($!)
slurmd -D >>"$TMP/slurmd.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do
    sinfo -h -o %T 2>/dev/null | grep -qx idle && break
    sleep 0.3
done
sinfo -h -o %T | grep -qx idle || { echo "slurm_test: the node did not come up" >&2; exit 1; }
echo "slurm_test: cluster up ($NODE, $CPUS CPUs, $MEM_MB MB) after $(( $(date +%s) - START )) s"

# A copy of the workflow (as the test suite does), so that .snakemake/,
# results and logs stay out of the checkout.
WORK=$TMP/work
mkdir -p "$WORK/src/fibrenet"
cp -r Snakefile workflow config profiles "$WORK/"
cp -r src/fibrenet/figures "$WORK/src/fibrenet/"
export PATH="$(dirname "$PYTHON"):$PATH"
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$TMP/numba_cache}
cd "$WORK"

T0=$(date +%s)
"$PYTHON" -m snakemake --configfile config/smoke.yaml --config results=results/local logs=logs/local \
    >"$TMP/local.log" 2>&1 || { tail -n 40 "$TMP/local.log" >&2; exit 1; }
T1=$(date +%s)
echo "slurm_test: local smoke run $((T1 - T0)) s"
"$PYTHON" -m snakemake --workflow-profile profiles/slurm --configfile config/smoke.yaml \
    --slurm-status-command squeue >"$TMP/slurm.log" 2>&1 \
    || { tail -n 60 "$TMP/slurm.log" >&2; exit 1; }
T2=$(date +%s)
N_JOBS=$(grep -c "Job .* has been submitted with SLURM jobid" "$TMP/slurm.log" || true)
echo "slurm_test: smoke run through profiles/slurm $((T2 - T1)) s ($N_JOBS SLURM jobs)"
[ "$N_JOBS" -gt 0 ] || { echo "slurm_test: no job was submitted to SLURM" >&2; exit 1; }

# Same code, inputs and thread counts: the results must agree to round-off
# (1e-12 of each variable's largest magnitude).
"$PYTHON" "$REPO/.ci/compare_results.py" results/local results/smoke
echo "slurm_test: passed in $(( $(date +%s) - START )) s"
