#!/usr/bin/env bash
# The README's commands, in the order a newcomer runs them, on this checkout: the set-up block
# under "Build, test, run", then the "Other commands" block. Each line runs as written, except:
#   - `scripts/test.sh` (the tests: .ci/run runs them itself);
#   - `some.bts` (a placeholder) becomes trees/minecraft.bts;
#   - `train` lines get `--plan` (the helper is started and plans every job; training itself takes
#     hours), and `cargo bench` gets `--no-run` (the benchmarks are built, not timed).
# A command that fails fails the script, naming it.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v dot >/dev/null || { apt-get update -qq && apt-get install -y -qq graphviz >/dev/null; }
# The shell blocks of the README up to its first `text` block (the language guide): the set-up
# and the other commands.
mapfile -t commands < <(awk '
    /^```text/ { exit }
    /^```sh/ { inside = 1; next }
    /^```/ { inside = 0; next }
    inside && NF { sub(/[[:space:]]+#.*$/, ""); print }
' README.md)
[ "${#commands[@]}" -ge 10 ] || { echo "FAIL: found ${#commands[@]} README commands" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out" tree.svg' EXIT
n=0
for c in "${commands[@]}"; do
    case $c in
        scripts/test.sh*) echo "skip (run by .ci/run): $c"; continue ;;
    esac
    c=${c//some.bts/trees/minecraft.bts}
    case $c in
        *" train"*) c="$c --plan" ;;
        "cargo bench"*) c="$c --no-run" ;;
    esac
    n=$((n + 1))
    echo "README command $n: $c"
    if ! bash -o pipefail -c "$c" >"$out/$n.out" 2>"$out/$n.err"; then
        echo "FAIL: README command \`$c\`" >&2
        tail -20 "$out/$n.err" >&2
        exit 1
    fi
done
[ -s tree.svg ] || { echo "FAIL: the README's dot command made no tree.svg" >&2; exit 1; }
echo "all $n README commands ran"
