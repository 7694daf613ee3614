#!/usr/bin/env bash
# The Ray sweep tested for real: a local Ray cluster on this machine (a head with no CPUs and two
# workers of one CPU each), the minecraft tree's 24 jobs of SWEEP_STEPS steps (default 8192) run by
# scripts/ray_sweep.py, one worker killed with SIGKILL while it trains a job; then the merged
# policies, logs, checkpoints and plots must be byte-identical to one-machine `btc train` of the
# same seed and steps.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${SWEEP_STEPS:-8192}
bash scripts/fetch-libtorch.sh
bash scripts/python-env.sh
# The dev profile: the build `scripts/test.sh` already made (the test is of the path, not the speed).
cargo build --quiet
export PATH="$PWD/.venv/bin:$PATH"
btc=target/debug/btc
work=$(mktemp -d)
port=$(python -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
stop() { ray stop --force >/dev/null 2>&1 || true; rm -rf "$work"; }
trap stop EXIT
args=(--seed 7 --timesteps "$steps")

"$btc" train trees/minecraft.bts "${args[@]}" --jobs 2 --out "$work/one" >/dev/null

# Ray's token authentication, with a token of this run's own.
export RAY_AUTH_TOKEN_PATH="$work/ray-token"
python -c 'import secrets; print(secrets.token_hex(32))' >"$RAY_AUTH_TOKEN_PATH"
ray start --head --port "$port" --num-cpus 0 --disable-usage-stats >/dev/null
for _ in 1 2; do
    ray start --address "127.0.0.1:$port" --num-cpus 1 >/dev/null
done
export BTC_RAY_ATTEMPTS="$work/attempts"
python scripts/ray_sweep.py trees/minecraft.bts --address "127.0.0.1:$port" --btc "$btc" \
    --out "$work/ray" -- "${args[@]}" >"$work/driver.log" 2>&1 &
driver=$!

# The first job to start training: kill the Ray worker that runs it.
victim=
for _ in $(seq 600); do
    kill -0 "$driver" 2>/dev/null || break
    child=$(pgrep -f "btc-train train trees/minecraft.bts --job" | head -1 || true)
    if [ -n "$child" ]; then
        victim=$(ps -o ppid= -p "$child" | tr -d ' ')
        [ -n "$victim" ] && break
    fi
    sleep 0.1
done
[ -n "$victim" ] || { echo "FAIL: no job started"; cat "$work/driver.log"; exit 1; }
sleep 0.5
kill -9 "$victim"
echo "killed Ray worker $victim (training: btc-train $child)"
if ! wait "$driver"; then
    echo "FAIL: the driver failed"; cat "$work/driver.log"; exit 1
fi
sleep 0.2
if kill -0 "$child" 2>/dev/null; then
    echo "FAIL: the killed worker's btc-train $child lives on"; exit 1
fi
tries=$(wc -l <"$work/attempts")
jobs=$("$btc" train trees/minecraft.bts "${args[@]}" --plan | wc -l)
grep -q " $victim\$" "$work/attempts" || { echo "FAIL: $victim ran no job"; exit 1; }
[ "$tries" -gt "$jobs" ] || { echo "FAIL: $jobs jobs, $tries tries: the killed job was not tried again"; exit 1; }
same=$(cd "$work/one" && find . -type f ! -name '*.lock' | sort)
[ "$same" = "$(cd "$work/ray" && find . -type f ! -name '*.lock' | sort)" ] || { echo "FAIL: other files"; exit 1; }
for f in $same; do
    cmp -s "$work/one/$f" "$work/ray/$f" || { echo "FAIL: $f differs"; exit 1; }
done
echo "ray sweep: $jobs jobs in $tries tries on 2 workers, one killed; $(echo "$same" | wc -l) files byte-identical to one-machine btc train"
