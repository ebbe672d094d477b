#!/usr/bin/env bash
# A real Slurm run of scripts/slurm_shards.sh (issue 17, item 4), registered in CTest with the
# label "slurm" (tests/CMakeLists.txt; `ctest -L slurm`).
#
#   tests/scripts/slurm_cluster_test.sh [GROP_BINARY]      (default: build/bin/grop)
#
# Starts a private single-node cluster on localhost, everything under one temporary folder:
#   - munged with a freshly generated key and its own socket (not /run/munge);
#   - slurmctld and slurmd from a generated slurm.conf (state, spool, pid and log files in the
#     folder, the node's real hostname and CPU layout, free TCP ports, no cgroups, no accounting).
# Then it submits a 4-shard `random` run with scripts/slurm_shards.sh on a small pair list made
# here, requeues one array task while it is running (`scontrol requeue ARRAY_TASK`, so that the
# task's `--resume` must continue its shard), waits for the dependent merge job, and checks that
#   - the merged results equal a single-process `grop run` of the same list and options row for
#     row (time_s aside), in list order;
#   - the requeued task ran twice (Restarts=1) and its second session resumed the first one's rows
#     instead of starting over (provenance `sessions`: already_done = the rows written before).
#
# Every daemon it starts is stopped on exit, pass or fail (trap on EXIT; INT/TERM/HUP exit too),
# and the test fails if any process it started (daemons, slurmstepd, the jobs' grop) is left,
# killing it (our_pids: a tag in the environment, or an open file in the temporary folder).
# As a last resort against a SIGKILL of this script (trap not run), each daemon runs under
# `timeout`, so it dies on its own after MAX_S seconds.
#
# Exit 77 (CTest SKIP_RETURN_CODE) with the reason when Slurm or MUNGE is not installed
# (scripts/setup.sh installs Debian's slurm-wlm and munge) or when not run as root (the daemons
# run as root here: SlurmUser=root, as in CI). KEEP=1 keeps the temporary folder; it is always
# kept, and its path printed, when the test fails.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
grop=$(realpath "${1:-$repo/build/bin/grop}")
MAX_S=${MAX_S:-240}  # the whole test's own deadline (CTest's TIMEOUT is a little longer)
started=$SECONDS

skip() {
  echo "SKIPPED: $*"
  exit 77
}
for cmd in slurmctld slurmd sbatch scontrol squeue scancel munged munge unmunge python3; do
  command -v "$cmd" >/dev/null ||
    skip "'$cmd' not found: install Debian's slurm-wlm and munge (scripts/setup.sh)"
done
[[ $(id -u) -eq 0 ]] || skip "needs root (the private slurmctld/slurmd run as root); id -u is $(id -u)"
[[ -x $grop ]] || {
  echo "FAIL: no grop binary at $grop"
  exit 1
}

# A short path: the MUNGE socket's path must fit in sockaddr_un (108 bytes).
tmp=$(mktemp -d /tmp/grop-slurm.XXXXXX)
tag="grop-slurm-test:$tmp"
mkdir -p "$tmp"/{munge,state,spool,log,run,out}
chmod 755 "$tmp" # munged refuses a socket in a folder that not everyone may enter
export SLURM_CONF=$tmp/slurm.conf # read by sbatch, scontrol, squeue and scancel
ok=0
pids=() # our daemons, in start order
reference_pid="" # the single-process `grop run`, until it is waited for

log() { printf '[%3ds] %s\n' $((SECONDS - started)) "$*"; }

# The pids of the processes this test started, still alive: those whose environment carries our
# tag (daemons, job scripts, the jobs' grop), and those that hold a file in the temporary folder
# open (slurmstepd: it clears its environment, but keeps slurmd's log open). Never this shell
# or the scan itself (neither holds such a file nor has the tag; excluded anyway).
our_pids() {
  python3 - "$tag" "$tmp/" "$$" <<'EOF'
import os, sys
needle = ("GROP_SLURM_TEST_TAG=" + sys.argv[1]).encode() + b"\0"
folder, me = sys.argv[2], {sys.argv[3], str(os.getpid()), str(os.getppid())}
for pid in filter(str.isdigit, os.listdir("/proc")):
    if pid in me:
        continue
    try:
        with open(f"/proc/{pid}/environ", "rb") as f:
            ours = needle in f.read() + b"\0"
        fds = f"/proc/{pid}/fd"
        ours = ours or any(os.readlink(f"{fds}/{fd}").startswith(folder) for fd in os.listdir(fds))
    except OSError:
        continue
    if ours:
        print(pid)
EOF
}

# Waits up to $1 seconds for the command after it to succeed; 1 when it never did.
wait_until() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    ((SECONDS < deadline)) || return 1
    sleep 0.5
  done
}

stop_pid() { # TERM, then KILL after 10 s
  local pid=$1
  kill -TERM "$pid" 2>/dev/null || return 0
  for _ in $(seq 20); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.5
  done
  kill -KILL "$pid" 2>/dev/null || true
}

# No job in the queue and no job step's socket (NODE_JOBID.STEP) in slurmd's spool folder.
no_steps_left() { ! compgen -G "$tmp/spool/${node:-?}_*" >/dev/null && [[ -z $(squeue -h 2>/dev/null) ]]; }

cleanup() {
  local rc=$? left
  trap - EXIT INT TERM HUP
  set +e
  # Jobs first, while slurmctld and slurmd can still end them (and their slurmstepd) cleanly.
  if ((${#pids[@]} >= 2)) && kill -0 "${pids[1]}" 2>/dev/null; then
    scancel --user "$(id -un)" 2>/dev/null
    wait_until 20 no_steps_left || log "jobs still running at cleanup"
  fi
  # The reference run, if the test failed while it ran (its pid is not reaped yet, so not reused).
  [[ -n $reference_pid ]] && stop_pid "$reference_pid"
  # Then the daemons, the last started first (slurmd, slurmctld, munged).
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    stop_pid "${pids[i]}"
    wait "${pids[i]}" 2>/dev/null
  done
  left=$(our_pids)
  if [[ -n $left ]]; then
    echo "FAIL: processes left behind, killed now:"
    for pid in $left; do
      ps -o pid=,args= -p "$pid"
      kill -KILL "$pid" 2>/dev/null
    done
    ok=0
    ((rc)) || rc=1
  fi
  if ((ok)) && [[ -z ${KEEP:-} ]]; then
    rm -rf "$tmp"
  else
    echo "temporary folder kept: $tmp"
    if ((!ok)); then
      for f in "$tmp"/log/* "$tmp"/out/*.slurm.log; do
        [[ -f $f ]] && {
          echo "---- $f (last lines)"
          tail -n 15 "$f"
        }
      done
    fi
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

fail() {
  echo "FAIL: $*"
  exit 1
}

# Runs a daemon in the background with our tag, under `timeout` (see the top), its output in
# log/NAME.out; records its pid.
daemon() {
  local name=$1
  shift
  GROP_SLURM_TEST_TAG=$tag timeout --kill-after=10 "$MAX_S" "$@" >"$tmp/log/$name.out" 2>&1 &
  pids+=($!)
}

# Two free TCP ports for slurmctld and slurmd (not Slurm's defaults 6817/6818, which a real
# installation on this machine may be using).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks: s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))')

# A copy of grop: the reference, the shards and the merge run the same program, even when
# build/bin/grop is relinked meanwhile (as it is in a shared checkout while others build).
mkdir -p "$tmp/bin"
cp "$grop" "$tmp/bin/grop"
grop=$tmp/bin/grop

# ---- MUNGE: Slurm's authentication, with our own key and socket.
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge/munge.socket
daemon munged munged --foreground --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed"
munge_works() { munge -n -S "$socket" 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1; }
wait_until 15 munge_works || fail "munged did not start (log/munged.log)"
log "munged up"

# ---- slurm.conf. The node line is this machine's own layout as slurmd reports it (hostname,
# CPUs, sockets, cores, threads), without RealMemory: memory is not a scheduled resource here.
node_line=$(slurmd -C | head -n 1 | sed -E 's/ RealMemory=[0-9]+//')
node=$(sed -E 's/^NodeName=([^ ]+).*/\1/' <<<"$node_line")
cat >"$SLURM_CONF" <<EOF
# Generated by tests/scripts/slurm_cluster_test.sh: a private single-node cluster.
ClusterName=groptest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
# Our munged; cred_expire is also how long a requeued job must wait before it may start again
# (default 120 s; Slurm takes values under 5 as 120). Seen here: restarted 6 s after the requeue.
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket,cred_expire=5
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups (containers and CI machines often cannot delegate them): processes are tracked
# through /proc, no CPU binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
MailProg=/bin/true
# CPUs are the consumable resource, so two 1-CPU tasks share a 2-core machine.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
# SIGTERM, then SIGKILL this much later: grop stops within a pair (exit 130).
KillWait=5
# Finished jobs stay visible to scontrol for the checks below.
MinJobAge=600
InactiveLimit=0
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=grop Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

# ---- The daemons, in the foreground (-D) so that their pids are ours to stop.
daemon slurmctld slurmctld -D -i -f "$SLURM_CONF"
daemon slurmd slurmd -D -f "$SLURM_CONF" -N "$node"
node_idle() { scontrol -o show node "$node" 2>/dev/null | grep -qE 'State=IDLE( |$)'; }
wait_until 30 node_idle || fail "node $node never became idle: $(scontrol -o show node "$node" 2>&1)"
log "slurmctld and slurmd up, node $node idle"

# ---- A small runnable pair list: examples/foreign_list.py writes one (no images, no hash),
# `grop pairs seal` fills in count and sha256, and plain PNGs are written for every view.
python3 "$repo/examples/foreign_list.py" "$tmp/list" --pairs 40 --seed 5 >/dev/null
"$grop" pairs seal "$tmp/list/foreign-pairs.json" "$tmp/pairs.json" >/dev/null
python3 - "$tmp/pairs.json" <<'EOF'
import hashlib, json, os, struct, sys, zlib

def write_png(path, w, h, rgb):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\0" + bytes(rgb) * w for _ in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(rows, 1)) + chunk(b"IEND", b""))

lst = json.load(open(sys.argv[1]))
root = os.path.join(os.path.dirname(sys.argv[1]), lst["dataset"]["root"])
for p in lst["pairs"]:
    for view in (p["reference"], p["query"]):
        path = os.path.join(root, view["image"])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        write_png(path, 640, 480, hashlib.sha256(view["image"].encode()).digest()[:3])
EOF

# ---- The reference: one process, same method and options, in the background meanwhile.
options="seed=3 delay_ms=400" # 10 pairs per shard, about 4 s of work per task
sets=()
for kv in $options; do sets+=(--set "$kv"); done
"$grop" run --method random --pairs "$tmp/pairs.json" --out "$tmp/reference.csv" "${sets[@]}" \
  --threads 4 >"$tmp/log/reference.out" 2>&1 &
reference_pid=$!

# ---- The run under test.
GROP_SLURM_TEST_TAG=$tag METHOD=random SET="$options" PAIRS="$tmp/pairs.json" OUT="$tmp/out" N=4 \
  THREADS=1 TIME=00:05:00 GROP="$grop" "$repo/scripts/slurm_shards.sh" >"$tmp/log/submit.out" 2>&1 ||
  fail "scripts/slurm_shards.sh failed: $(cat "$tmp/log/submit.out")"
array_id=$(sed -nE 's/^submitted array job ([0-9]+) .*/\1/p' "$tmp/log/submit.out")
merge_id=$(sed -nE 's/^submitted merge job ([0-9]+) .*/\1/p' "$tmp/log/submit.out")
[[ -n $array_id && -n $merge_id ]] || fail "unexpected output: $(cat "$tmp/log/submit.out")"
log "submitted array job $array_id, merge job $merge_id"

job_field() { # job_field JOB FIELD: one field of `scontrol show job`
  scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1
}
rows() { # complete rows of a results file (header aside)
  local n=0
  [[ -f $1 ]] && n=$(($(wc -l <"$1") - 1))
  echo $((n < 0 ? 0 : n))
}

# ---- Requeue task 0 while it runs, once it has written a row but not all of its 10 (its 10
# pairs take 4 s: time enough for scontrol, even on a busy machine).
victim=${array_id}_0
shard0=$tmp/out/shard-0-of-4.csv
task0_midway() { [[ $(job_field "$victim" JobState) == RUNNING ]] && (($(rows "$shard0") >= 1)); }
wait_until 60 task0_midway || fail "task $victim never ran (state $(job_field "$victim" JobState))"
before=$(rows "$shard0")
scontrol requeue "$victim" || fail "scontrol requeue $victim failed"
log "requeued $victim with $before of 10 rows written"
((before < 10)) || fail "task $victim had finished before the requeue ($before rows)"

# ---- Wait for the merge job.
merge_done() {
  local state reason
  state=$(job_field "$merge_id" JobState)
  reason=$(job_field "$merge_id" Reason)
  case $state in
  COMPLETED) return 0 ;;
  FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
    fail "merge job $merge_id ended $state ($(cat "$tmp/out/merge.slurm.log" 2>/dev/null))" ;;
  esac
  [[ $reason != DependencyNeverSatisfied ]] ||
    fail "merge job $merge_id: dependency never satisfied (a shard task failed)"
  return 1
}
wait_until $((MAX_S - (SECONDS - started) - 30)) merge_done ||
  fail "merge job $merge_id not done in time (state $(job_field "$merge_id" JobState))"
log "merge job done"
rc=0
wait "$reference_pid" || rc=$?
reference_pid=""
((rc == 0)) || fail "the reference run failed: $(tail -n 3 "$tmp/log/reference.out")"

# ---- The checks.
restarts=$(job_field "$victim" Restarts)
[[ $restarts == 1 ]] || fail "task $victim: Restarts=$restarts, expected 1"
python3 - "$tmp" <<'EOF' || fail "results differ (above)"
import csv, json, sys

tmp = sys.argv[1]
def rows(path):  # [(pair_id, row without time_s)] in file order
    with open(path, newline="") as f:
        return [(r["pair_id"], {k: v for k, v in r.items() if k != "time_s"}) for r in csv.DictReader(f)]

ids = [p["id"] for p in json.load(open(f"{tmp}/pairs.json"))["pairs"]]
merged, reference = rows(f"{tmp}/out/all.csv"), dict(rows(f"{tmp}/reference.csv"))
errors = []
if [i for i, _ in merged] != ids:
    errors.append(f"merged pair ids are not the list's, in its order ({len(merged)} rows, {len(ids)} pairs)")
if len(reference) != len(ids):
    errors.append(f"the reference has {len(reference)} rows for {len(ids)} pairs")
for i, row in merged:
    if reference.get(i) != row:
        errors.append(f"{i}: merged {row} != reference {reference.get(i)}")
bad = [r for _, r in merged if r["status"] != "ok"]
if bad:
    errors.append(f"{len(bad)} rows not ok, e.g. {bad[0]}")

# The requeued shard: two sessions, the second resuming the first's rows.
sessions = json.load(open(f"{tmp}/out/shard-0-of-4.json"))["sessions"]
summary = [(s["status"], s["resumed"], s["already_done"], s["rows_written"]) for s in sessions]
print(f"shard 0 sessions (status, resumed, already_done, rows_written): {summary}")
if len(sessions) != 2:
    errors.append(f"shard 0 has {len(sessions)} sessions, expected 2 (one per start)")
else:
    first, second = sessions
    if first["status"] == "complete" or first["rows_written"] == 0:
        errors.append("shard 0's first session was not stopped midway")
    if not second["resumed"] or second["already_done"] != first["rows_written"]:
        errors.append("shard 0's second session did not continue the first one's rows")
    if second["already_done"] + second["rows_written"] != 10:
        errors.append("shard 0's sessions do not add up to its 10 pairs")
for e in errors:
    print(e)
sys.exit(1 if errors else 0)
EOF
log "merged results equal the single-process run; task $victim was requeued and resumed"
ok=1
echo "PASSED in $((SECONDS - started)) s"
