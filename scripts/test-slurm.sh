#!/usr/bin/env bash
# The Slurm sweep tested for real: a one-node Slurm cluster on this machine (munged, slurmctld and
# slurmd of Debian's slurm-wlm, started here as root with state, spool and logs in a temporary
# folder, and stopped on exit), the minecraft sweep submitted with the shipped
# deploy/slurm/submit.sh as the README says, in fewer tasks than jobs and an array with a step; one
# array task requeued (`scontrol requeue`) while it trains a job past its first checkpoint; the
# merge queued by the template (`--dependency=afterok`). Then: every task ran, the requeued one ran
# twice and resumed that job from its checkpoint, and every merged file is byte-identical to
# one-machine `btc train` with the same seed and steps.
# The sweep: chase_cow in nr_ee from four restarts (4 jobs, so that the merge keeps the best
# restart), SLURM_STEPS steps each (default 30720: 15 rollouts of 2048, a checkpoint
# after 10).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
steps=${SLURM_STEPS:-30720}
start=$SECONDS

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    [ "$(id -u)" = 0 ] || { echo "FAIL: slurm-wlm and munge are not installed, and installing them needs root"; exit 1; }
    echo "installing slurm-wlm and munge" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 ||
        { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null; }
fi
[ "$(id -u)" = 0 ] || { echo "FAIL: the test cluster's daemons run as root (SlurmUser=root)"; exit 1; }

bash scripts/fetch-libtorch.sh
# The dev profile: the build `scripts/test.sh` already made (the test is of the path, not the speed).
cargo build --quiet
export PATH="$repo/target/debug:$PATH"

work=$(mktemp -d)
chmod 755 "$work"
daemons=()
stop() {
    # Only the daemons started here, by the pids they wrote; each waited for, then killed outright.
    for pid in "${daemons[@]}"; do kill "$pid" 2>/dev/null || true; done
    for pid in "${daemons[@]}"; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
    rm -rf "$work"
}
trap stop EXIT
# Starts a daemon that forks into the background and records the pid it writes to $1.
daemon() {
    local pidfile=$1
    shift
    "$@"
    for _ in $(seq 100); do [ -s "$pidfile" ] && break; sleep 0.1; done
    [ -s "$pidfile" ] || fail "$1 wrote no pid file"
    daemons+=("$(cat "$pidfile")")
}
fail() {
    echo "FAIL: $* ($((SECONDS - start)) s in; load: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null))"
    echo "--- squeue"; squeue -o '%i %j %T %M %R' 2>&1 | head -20 || true
    echo "--- sinfo"; sinfo -N -o '%N %t %C %E' 2>&1 | head -5 || true
    for f in "$work"/slurmctld.log "$work"/slurmd.log "$work"/submit/*.out; do
        [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }
    done
    exit 1
}

# MUNGE with a key and a socket of this run's own, beside any munged the machine runs.
mkdir -p "$work/munge" "$work/munge-run" "$work/state" "$work/spool" "$work/submit"
chmod 700 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key"
chmod 400 "$work/munge/munge.key"
daemon "$work/munge-run/munged.pid" munged --force --key-file="$work/munge/munge.key" \
    --socket="$work/munge-run/socket" --pid-file="$work/munge-run/munged.pid" \
    --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed"

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }
host=$(hostname -s)
# cred_expire: a requeued job waits this long before it may start again (Slurm's default is 120 s).
cat >"$work/slurm.conf" <<EOF
ClusterName=btc-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge-run/socket,cred_expire=10
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
daemon "$work/slurmctld.pid" slurmctld -i
daemon "$work/slurmd.pid" slurmd
for _ in $(seq 100); do
    [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
    sleep 0.2
done
[ "$(sinfo -h -o %t 2>/dev/null)" = idle ] || fail "the node did not come up idle"

args=(--seed 3 --timesteps "$steps" --action chase_cow --config nr_ee --restarts 4)
tree=trees/minecraft.bts
"$repo/target/debug/btc" train "$tree" "${args[@]}" --jobs 2 --out "$work/one" >/dev/null &
one=$!

# The sweep, submitted as the README says: fewer tasks than jobs (each a shard), numbered in steps.
btc train "$tree" "${args[@]}" --plan --out "$work/sweep" >"$work/plan.jsonl"
jobs=$(wc -l <"$work/plan.jsonl")
tasks=$((jobs / 2))
step=2
told=$(cd "$work/submit" && TREE="$repo/$tree" OUT="$work/sweep" POLICIES="$work/policies" \
    TASKS=$tasks STEP=$step "$repo/deploy/slurm/submit.sh" "${args[@]}")
echo "$told"
array=$(sed -n 's/.*: array \([0-9]*\) .*/\1/p' <<<"$told")
merge=$(sed -n 's/.*, merge \([0-9]*\) queued.*/\1/p' <<<"$told")
[ -n "$array" ] && [ -n "$merge" ] || fail "submit.sh said: $told"
squeue -h -j "$merge" -o %E | grep -q "afterok:$array" || fail "the merge does not wait for the array"

# A loaded machine trains slowly: the waits below are bounded in seconds ($SLURM_WAIT, 900 by
# default), and say every 30 s what each job is doing.
wait_s=${SLURM_WAIT:-900}
progress() {
    echo "waiting for $1 ($((SECONDS - start)) s in): $(squeue -h -o '%i %T %M' 2>/dev/null | tr '\n' ' ')" >&2
}

# The first job seen past a checkpoint, before its end: requeue the task that trains it.
rollouts=$((steps / 2048))
victim=
deadline=$((SECONDS + wait_s))
said=$SECONDS
while [ $SECONDS -lt $deadline ]; do
    [ $((SECONDS - said)) -lt 30 ] || { progress "a job between its checkpoints"; said=$SECONDS; }
    for ckpt in "$work"/sweep/*.checkpoint.btp; do
        [ -f "$ckpt" ] || continue
        stem=$(basename "$ckpt" .checkpoint.btp)
        rows=$(($(wc -l <"$work/sweep/$stem.csv") - 1))
        if [ "$rows" -lt "$rollouts" ]; then
            victim=$stem
            break 2
        fi
    done
    sleep 0.05
done
[ -n "$victim" ] || fail "no job was seen between its checkpoints within $wait_s s"
index=$(grep -n -F "/$victim.checkpoint.btp\"" "$work/plan.jsonl" | cut -d: -f1)
[ -n "$index" ] || fail "job $victim is not in the plan"
task=$((((index - 1) % tasks) * step))
scontrol requeue "${array}_${task}"
echo "requeued task ${array}_$task while it trained $victim ($rows of $rollouts rollouts checkpointed)"

deadline=$((SECONDS + wait_s))
said=$SECONDS
while [ -n "$(squeue -h -o %i 2>/dev/null)" ] && [ $SECONDS -lt $deadline ]; do
    [ $((SECONDS - said)) -lt 30 ] || { progress "the queue to empty"; said=$SECONDS; }
    sleep 0.2
done
[ -z "$(squeue -h -o %i)" ] || fail "jobs are left in the queue after $wait_s s"
wait "$one" || fail "one-machine btc train failed"

# Every task ran to its end; the requeued one twice, resuming the victim from its checkpoint.
for ((t = 0; t < tasks; t++)); do
    out="$work/submit/btc-sweep-${array}_$((t * step)).out"
    [ -f "$out" ] || fail "task $((t * step)) wrote no output"
    grep -q '^policies, logs and plots in' "$out" || fail "task $((t * step)) did not finish: $(tail -3 "$out")"
done
requeued="$work/submit/btc-sweep-${array}_$task.out"
grep -q 'DUE TO JOB REQUEUE' "$requeued" || fail "task $task was not requeued"
resumed=$(grep -o "^$(sed 's/\./\//' <<<"$victim"): resumed at [0-9]* steps" "$requeued" || true)
[ -n "$resumed" ] || fail "task $task did not resume $victim from its checkpoint"
[ -f "$work/submit/btc-merge-$merge.out" ] || fail "the merge did not run"
grep -q '^policies, logs and plots in' "$work/submit/btc-merge-$merge.out" || fail "the merge failed"

same=$(cd "$work/one" && find . -type f ! -name '*.lock' | sort)
[ "$same" = "$(cd "$work/policies" && find . -type f ! -name '*.lock' | sort)" ] || fail "other files"
for f in $same; do
    cmp -s "$work/one/$f" "$work/policies/$f" || fail "$f differs"
done
echo "$resumed (task $task, run twice)"
echo "slurm sweep: $jobs jobs in $tasks array tasks (step $step), one requeued mid-job, merge after the array; $(wc -l <<<"$same") files byte-identical to one-machine btc train ($((SECONDS - start)) s)"
