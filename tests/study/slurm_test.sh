#!/usr/bin/env bash
# The Slurm backend for real (label `slurm`): a single-node cluster on localhost (a generated
# slurm.conf and munge key in a temporary folder; munged, slurmctld and slurmd as root), a
# 20-point study submitted with `armlab sweep --backend slurm --wait` as a job array, and its
# merged points.csv compared byte for byte with the local backend's. The daemons are stopped
# at the end. No cgroup is needed (proctrack/linuxproc, task/none, and a cgroup.conf that keeps
# slurmd from looking for a cgroup filesystem), so it runs in containers and chroots too.
# Exit 77 (ctest: skipped) only when a daemon cannot start here, with the daemon's own reason.
# Usage: slurm_test.sh ARMLAB_EXE SOURCE_DIR
set -uo pipefail
ARMLAB=$1
SRC=$2
start_s=$SECONDS

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
find_bin() { command -v "$1" 2>/dev/null || { [ -x "/usr/sbin/$1" ] && echo "/usr/sbin/$1"; }; }

[ "$(id -u)" -eq 0 ] || skip "the test cluster's daemons run as root; run the test as root"
for b in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
  [ -n "$(find_bin "$b")" ] || skip "$b is not installed (scripts/deps.sh installs slurm-wlm and munge)"
done
MUNGED=$(find_bin munged)
SLURMCTLD=$(find_bin slurmctld)
SLURMD=$(find_bin slurmd)

T=$(mktemp -d /tmp/armlab-slurm.XXXXXX)
cleanup() {
  for f in "$T/slurmd.pid" "$T/slurmctld.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null
  done
  for f in "$T/slurmd.pid" "$T/slurmctld.pid"; do
    if [ -s "$f" ]; then
      pid=$(cat "$f")
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
      kill -9 "$pid" 2>/dev/null
    fi
  done
  [ -S "$T/munge.socket" ] && "$MUNGED" -s -S "$T/munge.socket" >/dev/null 2>&1
  rm -rf "$T"
}
trap cleanup EXIT
show_logs() { for f in "$T"/log/*.log; do echo "--- $f"; tail -n 15 "$f"; done; }
# The daemon's last error line, for the skip message ("slurmd cannot start: <why>").
why() { grep -h -i "error\|fatal" "$T/log/$1.log" 2>/dev/null | tail -n 1 | sed 's/^\[[^]]*\] //'; }

# Two free TCP ports (a connection that succeeds means the port is taken).
free_port() {
  local p
  for p in $(shuf -i 20000-60000 -n 50); do
    (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null || { echo "$p"; return; }
  done
  echo 0
}
CTLD_PORT=$(free_port)
SLURMD_PORT=$(free_port)
[ "$SLURMD_PORT" = "$CTLD_PORT" ] && SLURMD_PORT=$((CTLD_PORT + 1))

mkdir -p "$T/state" "$T/spool" "$T/log"
head -c 1024 /dev/urandom >"$T/munge.key"
chmod 400 "$T/munge.key"
"$MUNGED" -f --key-file="$T/munge.key" --socket="$T/munge.socket" --log-file="$T/log/munged.log" \
  --pid-file="$T/munged.pid" --seed-file="$T/munged.seed" ||
  { show_logs; skip "munged cannot start here: $(why munged)"; }

NODE=$(hostname -s)
cat >"$T/slurm.conf" <<CONF
ClusterName=armlabtest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
AuthInfo=socket=$T/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmdParameters=config_overrides
MinJobAge=60
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=armlab Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
# slurmd initialises its cgroup plugin even with proctrack/linuxproc and task/none: without a
# cgroup filesystem (a container, a chroot) 22.05's autodetect fails ("can't stat
# /sys/fs/cgroup/systemd/"). From 23.02 on, CgroupPlugin=disabled turns it off; before that,
# cgroup/v1 on an empty folder of our own satisfies its start-up checks, and nothing uses it.
SLURM_VERSION=$("$SLURMD" -V 2>/dev/null | awk '{print $2}')
if [ "$(printf '%s\n' "$SLURM_VERSION" 23.02 | sort -V | head -n 1)" = 23.02 ]; then
  echo "CgroupPlugin=disabled" >"$T/cgroup.conf"
else
  mkdir -p "$T/cgroup/systemd"
  printf 'CgroupPlugin=cgroup/v1\nCgroupMountpoint=%s\nCgroupAutomount=no\n' "$T/cgroup" \
    >"$T/cgroup.conf"
fi
export SLURM_CONF=$T/slurm.conf
"$SLURMCTLD" -f "$SLURM_CONF" -i ||
  { show_logs; skip "slurmctld cannot start here: $(why slurmctld)"; }
"$SLURMD" -f "$SLURM_CONF" -N "$NODE" || { show_logs; skip "slurmd cannot start here: $(why slurmd)"; }
up=0
for _ in $(seq 60); do
  if sinfo -h -N -o "%T" 2>/dev/null | grep -Eq "^(idle|mixed|allocated)"; then up=1; break; fi
  sleep 0.5
done
[ "$up" = 1 ] || { show_logs; sinfo; skip "the test cluster's node did not come up in 30 s"; }
echo "cluster up on $NODE (slurmctld :$CTLD_PORT, slurmd :$SLURMD_PORT) after $((SECONDS - start_s)) s"

STUDY=(--scenario "$SRC/assets/scenarios/paper_spiral.json" --set duration_s=1
  --sample model_uncertainty=uniform:0:1 --sample force=uniform:0:20 --samples 20 --seed 5)
"$ARMLAB" sweep "${STUDY[@]}" --out "$T/local" --jobs 2 >"$T/local.txt" 2>&1 ||
  { cat "$T/local.txt"; fail "the local backend failed"; }
t0=$SECONDS
"$ARMLAB" sweep "${STUDY[@]}" --out "$T/slurm" --backend slurm --partition armlab --tasks 5 \
  --array-limit 2 --time 00:10:00 --sbatch-arg=--job-name=armlab-test --wait >"$T/slurm.txt" 2>&1 ||
  { cat "$T/slurm.txt"; show_logs; fail "the slurm backend failed"; }
echo "slurm study: $((SECONDS - t0)) s"
cat "$T/slurm.txt"
job=$(cat "$T/slurm/slurm_job.txt")
n_out=$(ls "$T/slurm/logs/" | grep -c "^slurm_${job}_[0-4].out$")
[ "$n_out" = 5 ] || { ls "$T/slurm/logs"; fail "expected 5 array-task logs of job $job, found $n_out"; }
rows=$(($(wc -l <"$T/slurm/points.csv") - 1))
[ "$rows" = 20 ] || fail "points.csv has $rows rows, expected 20"
grep -q ",finished," "$T/slurm/points.csv" || fail "no finished point in points.csv"
cmp "$T/local/points.csv" "$T/slurm/points.csv" ||
  { diff "$T/local/points.csv" "$T/slurm/points.csv" | head; fail "slurm and local results differ"; }
cmp "$T/local/summary.md" "$T/slurm/summary.md" || fail "slurm and local summary.md differ"
# --collect merges the same results again.
rm "$T/slurm/points.csv"
"$ARMLAB" sweep --collect "$T/slurm" >/dev/null || fail "--collect failed"
cmp "$T/local/points.csv" "$T/slurm/points.csv" || fail "--collect gives other results"
echo "PASS: 20 points through a Slurm job array (job $job, 5 tasks) equal the local backend's" \
  "bit for bit; $((SECONDS - start_s)) s in all"
