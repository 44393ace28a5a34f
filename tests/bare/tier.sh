#!/bin/bash
# The bare-root tier: the artifacts of .ci/artifacts on a minimal Debian
# root that has no SUNDIALS, KLU, Rust or C compiler (debootstrap minbase
# with python3 and python3-venv only, from the mirror this machine's own apt
# sources name). There, in folders of their own:
#
#   - the wheel, from its file alone plus numpy and scipy from the package
#     index, runs the README's Python example, `stickleg replicate` (every
#     verdict as on this machine) and a run whose trace.csv and spikes.csv
#     `stickleg compare` finds equal, byte for byte, to this machine's run;
#   - the CLI archive, unpacked, does the same from any folder;
#   - `ldd` of every program and extension resolves nothing from outside the
#     wheel or the archive but glibc and the C/C++ runtime.
#
#   bash tests/bare/tier.sh [DIST_DIR] [REFERENCE_BINARY]
#
# Needs: root, debootstrap (apt-get install -y debootstrap), the artifacts
# in DIST_DIR (default dist/), and the program this machine's reference
# results come from (default target/release/stickleg; CI passes the test
# build, linked to Debian's shared SUNDIALS).
set -euo pipefail
if [[ -z ${STICKLEG_TIER_BOUNDED:-} ]]; then
    STICKLEG_TIER_BOUNDED=1 exec timeout --kill-after=30 1200 bash "$0" "$@"
fi
cd "$(dirname "$0")/../.."
repo=$PWD
dist=$(realpath "${1:-dist}")
reference=$(realpath "${2:-target/release/stickleg}")
wheel=$(ls "$dist"/stickleg-*.whl | head -1)
archive=$(ls "$dist"/stickleg-*-linux.tar.gz | head -1)
start=$SECONDS
say() { echo "== $* (at $((SECONDS - start)) s)"; }

# The mirror and suite of this machine's Debian, from its apt sources.
. /etc/os-release
suite=$VERSION_CODENAME
mirror=$(
    {
        cat /etc/apt/sources.list 2>/dev/null | awk -v s="$suite" '$1 == "deb" && $3 == s { print $2; exit }'
        for f in /etc/apt/sources.list.d/*.sources; do
            [[ -f $f ]] || continue
            awk -v s="$suite" '
                /^URIs:/ { uri = $2 }
                /^Suites:/ { for (i = 2; i <= NF; i++) if ($i == s) hit = 1 }
                /^$/ { if (hit && uri != "") { print uri; exit } uri = ""; hit = 0 }
                END { if (hit && uri != "") print uri }' "$f"
        done
    } | head -1
)
[[ -n $mirror ]] || { echo "bare tier: no apt source for $suite on this machine" >&2; exit 2; }

root=$(mktemp -d /tmp/stickleg-bare.XXXXXX)
cleanup() {
    local rc=$?
    for m in "$root/proc" "$root/dev"; do
        mountpoint -q "$m" && umount -l "$m"
    done
    rm -rf --one-file-system "$root"
    exit $rc
}
trap cleanup EXIT
say "debootstrap --variant=minbase $suite from $mirror"
debootstrap --variant=minbase --include=python3,python3-venv "$suite" "$root" "$mirror" >"$root.log" 2>&1 ||
    { tail -20 "$root.log" >&2; exit 1; }
rm -f "$root.log"
mount -t proc proc "$root/proc"
mount --bind /dev "$root/dev"
# DNS, the package index's settings and the CA bundle they name (data, not
# libraries: nothing here is a program or a library of the build machine).
cp /etc/resolv.conf "$root/etc/"
[[ -f /etc/pip.conf ]] && cp /etc/pip.conf "$root/etc/"
mkdir -p "$root/etc/ssl/certs"
cp /etc/ssl/certs/ca-certificates.crt "$root/etc/ssl/certs/"
in_root() {
    chroot "$root" /usr/bin/env -i PATH=/usr/bin:/bin HOME=/root LANG=C.UTF-8 \
        PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_CERT=/etc/ssl/certs/ca-certificates.crt \
        ${PIP_INDEX_URL:+PIP_INDEX_URL=$PIP_INDEX_URL} /bin/sh -euc "$1"
}
say "the root has no compiler, Rust, SUNDIALS or KLU"
in_root '! command -v cc && ! command -v gcc && ! command -v rustc && ! command -v cargo
    ! ls /usr/lib/*/libsundials* /usr/lib/*/libklu* 2>/dev/null'

# This machine's reference results, made by the release build.
ref=$root/ref
mkdir -p "$ref"
"$reference" run models/forward.json --t-end-ms 2000 --out "$ref/run" >/dev/null
"$reference" replicate --out "$ref/replicate" >/dev/null
verdicts() { # the verdict of every target of a replicate.json, one per line
    python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
def walk(v):
    if isinstance(v, dict):
        if "verdict" in v and "id" in v: print(v["id"], v["verdict"])
        for x in v.values(): walk(x)
    elif isinstance(v, list):
        for x in v: walk(x)
walk(d)' "$1" | sort
}
verdicts "$ref/replicate/replicate.json" >"$ref/verdicts"
[[ -s $ref/verdicts ]] || { echo "bare tier: no verdicts in replicate.json" >&2; exit 1; }
cp "$wheel" "$archive" "$root/"
cp "$repo/README.md" "$root/"

say "the wheel: pip install $(basename "$wheel") into a venv"
t0=$SECONDS
in_root "python3 -m venv /venv && /venv/bin/pip install -q /$(basename "$wheel")"
say "installed in $((SECONDS - t0)) s"
# The README's Python example, from an empty folder.
awk '/^```python$/ { on = 1; next } /^```$/ { on = 0 } on' "$repo/README.md" >"$root/example.py"
[[ -s $root/example.py ]] || { echo "bare tier: the README has no Python example" >&2; exit 1; }
in_root 'mkdir /empty && cd /empty && /venv/bin/python /example.py'
say "the README's Python example ran from an empty folder"

check_program() { # $1: the program in the root, $2: a folder name, $3: its forward.json
    in_root "mkdir -p /$2 && cd /$2 && $1 replicate --out rep >/dev/null &&
        $1 run $3 --t-end-ms 2000 --out run >/dev/null"
    verdicts "$root/$2/rep/replicate.json" >"$root/$2/verdicts"
    diff "$ref/verdicts" "$root/$2/verdicts" || { echo "bare tier: $2 replicate verdicts differ" >&2; exit 1; }
    in_root "cd /$2 && $1 compare /ref/run/trace.csv run/trace.csv && $1 compare /ref/run/spikes.csv run/spikes.csv"
    cmp "$ref/run/trace.csv" "$root/$2/run/trace.csv"
    cmp "$ref/run/spikes.csv" "$root/$2/run/spikes.csv"
    say "$2: replicate gives this machine's $(wc -l <"$ref/verdicts") verdicts; the run's files are the same bytes"
}
models=$(in_root '/venv/bin/python -c "import stickleg; print(stickleg.models_dir())"')
check_program /venv/bin/stickleg wheel "$models/forward.json"

say "the CLI archive, unpacked"
in_root "mkdir /cli && tar -C /cli -xzf /$(basename "$archive")"
cli=$(cd "$root/cli" && ls -d stickleg-*)
check_program "/cli/$cli/bin/stickleg" archive "/cli/$cli/models/forward.json"

say "ldd: nothing from outside the wheel or the archive but glibc and the C/C++ runtime"
in_root 'files="$(find /venv/lib -path "*stickleg*" -name "*.so*") /venv/lib/python3*/site-packages/stickleg/bin/stickleg $(ls /cli/*/bin/stickleg)"
    n=0
    for f in $files; do
        n=$((n + 1))
        ldd "$f" | awk -v f="$f" '\''
            /not found/ { print f ": " $0; bad = 1 }
            / => / && $3 !~ /stickleg/ && $1 !~ /^(libc|libm|libgcc_s|libstdc\+\+|libpthread|libdl|librt|ld-linux[-a-z0-9_]*)\.so/ { print f ": " $1 " => " $3; bad = 1 }
            END { exit bad }'\'' || exit 1
    done
    echo "$n files checked: $files"
    [ "$n" -ge 4 ]'
say "bare tier passed"
