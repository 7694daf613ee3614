#!/usr/bin/env bash
# Fetches the CPU parts of libtorch for tch 0.27 (PyTorch 2.15.0) from PyPI into ./libtorch, once.
# Only what a CPU build links and loads is kept; libtorch_cuda.so stays out, since tch-sys links it
# when it sees it and it pulls gigabytes of CUDA.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/libtorch"
[ -f "$dest/.complete" ] && exit 0
echo "fetching libtorch (PyTorch 2.15.0 CPU libraries, ~540 MB download, once) into $dest" >&2
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps --dest "$tmp/torch" "torch==2.15.0"
python3 -m pip download --quiet --dest "$tmp/cuda" "cuda-toolkit[cudart,cupti]==13.2.2"
rm -rf "$dest.partial"
mkdir -p "$dest.partial/lib"
wheel="$(ls "$tmp"/torch/torch-2.15.0-*.whl)"
python3 - "$wheel" "$dest.partial" <<'PY'
import sys, zipfile, os, shutil
wheel, dest = sys.argv[1], sys.argv[2]
keep = {"libtorch_cpu.so", "libc10.so", "libtorch.so", "libgomp.so.1"}
with zipfile.ZipFile(wheel) as z:
    for info in z.infolist():
        name = info.filename
        if name.startswith("torch/include/") and not name.endswith("/"):
            out = os.path.join(dest, "include", name[len("torch/include/"):])
        elif name.startswith("torch/lib/") and os.path.basename(name) in keep:
            out = os.path.join(dest, "lib", os.path.basename(name))
        else:
            continue
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with z.open(info) as src, open(out, "wb") as dst:
            shutil.copyfileobj(src, dst)
PY
for w in "$tmp"/cuda/*.whl; do
  python3 - "$w" "$dest.partial/lib" <<'PY'
import sys, zipfile, os, shutil, re
wheel, dest = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    for info in z.infolist():
        base = os.path.basename(info.filename)
        if re.fullmatch(r"lib(cudart|cupti)\.so\.13", base):
            with z.open(info) as src, open(os.path.join(dest, base), "wb") as dst:
                shutil.copyfileobj(src, dst)
PY
done
for need in libtorch_cpu.so libc10.so libtorch.so libgomp.so.1 libcudart.so.13 libcupti.so.13; do
  [ -f "$dest.partial/lib/$need" ] || { echo "fetch-libtorch: $need missing from the wheels" >&2; exit 1; }
done
touch "$dest.partial/.complete"
rm -rf "$dest"
mv "$dest.partial" "$dest"
echo "libtorch ready in $dest" >&2
