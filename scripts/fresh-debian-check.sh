#!/usr/bin/env bash
# Checks the README's Quick start on a bare Debian 12 (bookworm) root: debootstrap a minbase system
# (no compiler, no CMake), clone this repository into it, run the first command, then the second
# without its ASan pass. Needs root, debootstrap and Debian's package mirror; takes about 15 minutes.
# Not part of CI. Usage: sudo scripts/fresh-debian-check.sh [ROOT_DIR] [MIRROR]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
root=${1:-/tmp/mmm-fresh-debian12}
mirror=${2:-$(sed -n 's/^URIs: *//p' /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -1)}
mirror=${mirror:-http://deb.debian.org/debian}
command -v debootstrap >/dev/null || apt-get install -y -qq debootstrap
[ -x "$root/bin/bash" ] || debootstrap --variant=minbase bookworm "$root" "$mirror"
cp /etc/resolv.conf "$root/etc/resolv.conf"
rm -rf "$root/root/mmm"
git clone -q "$repo" "$root/root/mmm"
cleanup() { umount "$root/dev/pts" "$root/dev" "$root/proc" 2>/dev/null || true; }
trap cleanup EXIT
mount -t proc proc "$root/proc"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
in_root() { chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin /bin/bash -c "cd /root/mmm && $1"; }
echo "== first command: bash scripts/quickstart.sh" >&2
time in_root "bash scripts/quickstart.sh"
echo "== second command, without the ASan pass (../shared/data is absent: those tests skip)" >&2
time in_root "MMM_SKIP_ASAN=1 bash scripts/test.sh"
echo "fresh-debian-check: both commands passed in $root" >&2
