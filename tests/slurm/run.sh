#!/usr/bin/env bash
# A real SLURM, not a mock: runs sweeps/ci-small.toml as a 2-shard job array
# plus the merge job on a one-node cluster started here, and checks that the merged
# file is byte-identical to a single-process `drillsweep run`.
#
# Needs root and apt (Debian's slurm-wlm and munge are installed when missing). Where
# the machine cannot run it, it prints "SKIPPED: <why>" and exits 0; it prints
# "PASSED" only after the comparison succeeded, and exits non-zero when a job or the
# comparison fails. It stops the daemons it started (and only those).
#
# Environment: DRILLSWEEP_BIN  use this binary instead of `cargo build --release`
#              SLURM_TEST_TIMEOUT  seconds to wait for the jobs (default 300)
#              SLURM_TEST_KEEP=1  keep the scratch directory
set -uo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
TIMEOUT="${SLURM_TEST_TIMEOUT:-300}"

skip() { echo "SKIPPED: $*"; exit 0; }
fail() { echo "FAILED: $*"; exit 1; }

[ "$(id -u)" = 0 ] || skip "needs root to install and run the SLURM daemons (uid $(id -u))"

have_all() { command -v slurmctld && command -v slurmd && command -v munged && command -v sbatch; } >/dev/null 2>&1
export PATH="$PATH:/usr/sbin:/sbin"

T="$(mktemp -d /tmp/drillsweep-slurm.XXXXXX)"
STARTED=()   # PIDs of the daemons this script started

cleanup() {
  local rc=$?
  if [ -n "${SLURM_CONF:-}" ] && [ -f "${SLURM_CONF}" ] && [ ${#STARTED[@]} -gt 0 ]; then
    [ -n "${ARRAY_JOB:-}" ] && timeout 10 scancel "$ARRAY_JOB" >/dev/null 2>&1
    [ -n "${MERGE_JOB:-}" ] && timeout 10 scancel "$MERGE_JOB" >/dev/null 2>&1
  fi
  # Stop in reverse order of starting; each by its own PID.
  local i
  for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do
    kill "${STARTED[$i]}" 2>/dev/null
  done
  for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do
    local n=0
    while kill -0 "${STARTED[$i]}" 2>/dev/null && [ $n -lt 50 ]; do sleep 0.2; n=$((n + 1)); done
    kill -9 "${STARTED[$i]}" 2>/dev/null
  done
  if [ "${SLURM_TEST_KEEP:-0}" = 1 ]; then
    echo "slurm test: scratch kept in $T"
  else
    rm -rf "$T"
  fi
  exit $rc
}
trap cleanup EXIT

# PIDs of running processes named exactly $1 (read from /proc: no pgrep needed).
pids_of() {
  local p
  for p in /proc/[0-9]*; do
    [ "$(cat "$p/comm" 2>/dev/null)" = "$1" ] && echo "${p#/proc/}"
  done
}

# --- packages -------------------------------------------------------------------
BEFORE_MUNGED="$(pids_of munged)"
if ! have_all; then
  command -v apt-get >/dev/null 2>&1 || skip "slurmctld/slurmd/munged are not installed and apt-get is unavailable"
  echo "slurm test: installing slurm-wlm and munge (apt)"
  if ! timeout 600 apt-get update -q >"$T/apt.log" 2>&1; then
    tail -5 "$T/apt.log"
    skip "apt-get update failed (no package access?)"
  fi
  if ! DEBIAN_FRONTEND=noninteractive timeout 900 apt-get install -y -q --no-install-recommends \
      slurm-wlm munge >>"$T/apt.log" 2>&1; then
    tail -15 "$T/apt.log"
    skip "apt-get install slurm-wlm munge failed"
  fi
  have_all || skip "slurm-wlm and munge installed, but slurmctld/slurmd/munged/sbatch are still missing"
fi
# A munged that a package script started just now is ours to stop too.
for p in $(pids_of munged); do
  case " $BEFORE_MUNGED " in *" $p "*) ;; *) STARTED+=("$p") ;; esac
done
echo "slurm test: $(slurmctld -V 2>/dev/null), $(munged --version 2>&1 | head -1)"

# --- munge ----------------------------------------------------------------------
KEY=/etc/munge/munge.key
if [ ! -s "$KEY" ]; then
  mkdir -p /etc/munge
  if command -v mungekey >/dev/null 2>&1; then
    mungekey --create --keyfile="$KEY" || fail "mungekey could not create $KEY"
  else
    dd if=/dev/urandom of="$KEY" bs=1 count=1024 status=none || fail "could not create $KEY"
  fi
fi
MUNGE_USER=root
id munge >/dev/null 2>&1 && MUNGE_USER=munge
chown "$MUNGE_USER": "$KEY" && chmod 400 "$KEY"
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown "$MUNGE_USER": /run/munge /var/lib/munge /var/log/munge /etc/munge
chmod 755 /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  if [ "$MUNGE_USER" = munge ]; then
    runuser -u munge -- munged --foreground >"$T/munged.log" 2>&1 &
  else
    munged --foreground --force >"$T/munged.log" 2>&1 &
  fi
  STARTED+=("$!")
  for _ in $(seq 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    sleep 0.2
  done
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    cat "$T/munged.log"
    skip "munged did not start (see above)"
  fi
fi

# --- a one-node cluster -----------------------------------------------------------
HOST="$(hostname -s 2>/dev/null || hostname)"
mkdir -p "$T/state" "$T/spool" "$T/work"
export SLURM_CONF="$T/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=drillsweep-test
SlurmctldHost=${HOST}(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

diagnostics() {
  echo "--- slurmctld.log"; tail -20 "$T/slurmctld.log" "$T/slurmctld.out" 2>/dev/null
  echo "--- slurmd.log"; tail -20 "$T/slurmd.log" "$T/slurmd.out" 2>/dev/null
  echo "--- sinfo"; timeout 10 sinfo -N -l 2>&1
  echo "--- slurmd -C"; slurmd -C 2>&1 | head -2
}

slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
STARTED+=("$!")
slurmd -D -N localhost -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
STARTED+=("$!")

up=0
for _ in $(seq 60); do
  state="$(timeout 5 sinfo -h -N -n localhost -o %T 2>/dev/null | head -1)"
  case "$state" in idle*) up=1; break ;; esac
  sleep 1
done
if [ $up != 1 ]; then
  diagnostics
  skip "the SLURM daemons did not bring node localhost to idle within 60 s (node state: '${state:-none}')"
fi
echo "slurm test: cluster up ($(sinfo -h -o '%P %D %c %T' | head -1))"

# --- the binary --------------------------------------------------------------------
if [ -n "${DRILLSWEEP_BIN:-}" ]; then
  BIN="$DRILLSWEEP_BIN"
else
  (cd "$ROOT" && cargo build --release --quiet --bin drillsweep) || fail "cargo build --release failed"
  BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/drillsweep"
fi
[ -x "$BIN" ] || fail "no drillsweep binary at $BIN"
BIN="$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")"

# --- the sweep, as 2 shards + merge ---------------------------------------------------
cd "$T/work"
cp "$ROOT/sweeps/ci-small.toml" .
"$BIN" run ci-small.toml --quiet -o reference.parquet >/dev/null || fail "the single-process run failed"

out="$("$BIN" slurm ci-small.toml --shards 2 --cpus 1 --partition debug --time 00:10:00 --submit)" \
  || { echo "$out"; fail "drillsweep slurm --submit failed"; }
echo "$out"
ARRAY_JOB="$(sed -n 's/.*submitted array job \([0-9]*\).*/\1/p' <<<"$out")"
MERGE_JOB="$(sed -n 's/.* merge job \([0-9]*\) .*/\1/p' <<<"$out")"
[ -n "$ARRAY_JOB" ] && [ -n "$MERGE_JOB" ] || fail "no job ids in the output of drillsweep slurm --submit"
grep -q -- "--dependency=afterok:$ARRAY_JOB" <<<"$out" || fail "the merge job does not depend on the array job"

MERGED="$T/work/results/ci-small.parquet"
job_state() { timeout 10 scontrol show job "$1" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '; }
logs() { for f in "$T"/work/results/*.log; do [ -f "$f" ] && { echo "--- $f"; cat "$f"; }; done; }

t0=$SECONDS
while :; do
  ms="$(job_state "$MERGE_JOB")"
  as="$(job_state "$ARRAY_JOB")"
  case "$ms" in
    "COMPLETED ") break ;;
    *FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      logs; diagnostics; fail "merge job $MERGE_JOB ended $ms(array job $ARRAY_JOB: $as)" ;;
  esac
  case "$as" in
    *FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      logs; diagnostics; fail "array job $ARRAY_JOB: $as" ;;
  esac
  if [ $((SECONDS - t0)) -ge "$TIMEOUT" ]; then
    logs; timeout 10 squeue 2>&1; diagnostics
    fail "the jobs did not finish within $TIMEOUT s (array: ${as:-?}, merge: ${ms:-?})"
  fi
  sleep 1
done
echo "slurm test: array job $ARRAY_JOB and merge job $MERGE_JOB completed in $((SECONDS - t0)) s"

for k in 0 1; do
  [ -f "results/ci-small/part-$k-of-2.parquet" ] || fail "shard file results/ci-small/part-$k-of-2.parquet is missing"
done
[ -f "$MERGED" ] || { logs; fail "the merge job completed but $MERGED is missing"; }
if ! cmp "$MERGED" reference.parquet; then
  logs
  fail "the merged file differs from the single-process run's"
fi
echo "slurm test: $(stat -c %s "$MERGED") bytes, identical to the single-process run"
echo "PASSED"
