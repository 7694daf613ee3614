#!/usr/bin/env bash
# The README's commands, in the order a newcomer runs them, on this checkout: every `sh` block, each
# run as one script (so the tour's heredoc writes its file), with these changes:
#   - `scripts/test.sh` (the tests: .ci/run runs them itself) is left out;
#   - `some.bts` (a placeholder) becomes trees/minecraft.bts;
#   - a `train` line without `--timesteps` gets `--plan` (the helper is started and plans every job;
#     training the shipped policies takes hours);
#   - `cargo bench` is left out: its optimised build of the crate again (the bench profile's own,
#     about ten minutes here) would check nothing that `cargo clippy --all-targets` in .ci/run,
#     which compiles the benches, does not.
# What the tour writes (tour.bts, its policies, the pictures, the XML) is removed at the end.
# A block that fails fails the script, naming the command.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v dot >/dev/null || { apt-get update -qq && apt-get install -y -qq graphviz >/dev/null; }
out=$(mktemp -d)
made=(tour.bts tour.svg tree.svg tree.xml tour.html tour-bundle policies/tour)
for f in "${made[@]}"; do
    [ ! -e "$f" ] || { echo "FAIL: $f is in the way of the README's tour; move it" >&2; exit 1; }
done
trap 'rm -rf "$out" "${made[@]}"' EXIT
# Each block into a file of its own, its commands rewritten as above.
awk -v out="$out" '
    /^```sh/ { n++; inside = 1; file = sprintf("%s/block%02d.sh", out, n); next }
    /^```/ { inside = 0; next }
    !inside { next }
    /^scripts\/test\.sh/ { next }
    {
        line = $0
        gsub(/some\.bts/, "trees/minecraft.bts", line)
        if (!heredoc) sub(/[[:space:]]+#.*$/, "", line)
        if (line ~ /<<.EOF.$/) heredoc = 1
        else if (line == "EOF") heredoc = 0
        if (!heredoc && line ~ /scripts\/run\.sh train/ && line !~ /--timesteps/) line = line " --plan"
        if (!heredoc && line ~ /^cargo bench/) next
        print line >> file
    }
' README.md
blocks=("$out"/block*.sh)
[ "${#blocks[@]}" -ge 7 ] || { echo "FAIL: found ${#blocks[@]} README blocks" >&2; exit 1; }
n=0
for b in "${blocks[@]}"; do
    n=$((n + 1))
    echo "README block $n:"
    sed 's/^/    /' "$b"
    t=$SECONDS
    if ! bash -euo pipefail -x "$b" >"$out/$n.out" 2>"$out/$n.err"; then
        echo "FAIL: README block $n" >&2
        tail -20 "$out/$n.err" >&2
        exit 1
    fi
    echo "README block $n took $((SECONDS - t)) s"
done
for f in tour.svg tree.svg tree.xml tour.html tour-bundle/manifest.json policies/tour/chase_cow.nr_ee.btp; do
    [ -s "$f" ] || { echo "FAIL: the README's commands made no $f" >&2; exit 1; }
done
echo "all $n README blocks ran"
