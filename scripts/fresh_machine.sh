#!/usr/bin/env bash
# Developer tool: the README's Quick start on a fresh minimal Debian 12, in a chroot.
#
#   sudo bash scripts/fresh_machine.sh [REF]      REF: a commit or branch (default HEAD) of the
#                                                 repository this script is run from
#
# Builds (once, then reused) a Debian 12 root with `debootstrap --variant=minbase bookworm`
# holding only python3 python3-venv python3-pip git ca-certificates, from the Debian mirror this
# machine's apt uses. Each run copies that base to a new root, gives it this machine's CA
# certificates, its /etc/resolv.conf and a pip.conf naming only the certificate (no find-links, no
# extra or local index: pip sees the public index only), `git clone`s REF into /robotol (the
# committed state: uncommitted changes are not included), and runs in the chroot, with a clean
# environment:
#
#   bash scripts/run.sh --headless     (a new .venv: pip downloads, Qt's system libraries by apt)
#   bash scripts/test.sh               (LibreOffice by apt, lint, mypy, the whole test suite)
#
# timing each and printing the test summaries; it exits non-zero when either fails. Needs root
# (debootstrap, mount, chroot) and the network (the mirror, the package index).
#
#   ROBOTOL_FRESH_BASE=/var/tmp/robotol-fresh-base  the cached base root (rm -r it to rebuild)
#   ROBOTOL_FRESH_RUN=/var/tmp/robotol-fresh-run    this run's root and logs (run.log, test.log)
#   ROBOTOL_FRESH_KEEP=1                            keep the run's root afterwards (to look inside)
#   ROBOTOL_FRESH_MIRROR=URL                        another Debian mirror
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
ref=${1:-HEAD}
BASE=${ROBOTOL_FRESH_BASE:-/var/tmp/robotol-fresh-base}
RUN=${ROBOTOL_FRESH_RUN:-/var/tmp/robotol-fresh-run}
PACKAGES="python3 python3-venv python3-pip git ca-certificates"
CERT=/etc/ssl/certs/ca-certificates.crt

if [ "$(id -u)" -ne 0 ]; then
  echo "fresh_machine: needs root (debootstrap, mount, chroot): sudo bash $0 $*" >&2
  exit 1
fi
commit=$(git -C "$here" rev-parse --verify "$ref^{commit}")

# The Debian mirror and security mirror of this machine's apt (deb822 or one-line sources).
apt_uri() {  # $1: "debian" or "debian-security"
  local f uri
  for f in /etc/apt/sources.list.d/*.sources /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    uri=$(grep -vE '^\s*#' "$f" | grep -oE "(https?://[^ ]+/$1)/?( |$)" | head -1 | tr -d ' ' || true)
    if [ -n "$uri" ]; then echo "${uri%/}"; return; fi
  done
}
MIRROR=${ROBOTOL_FRESH_MIRROR:-$(apt_uri debian)}
MIRROR=${MIRROR:-http://deb.debian.org/debian}
SECURITY=$(apt_uri debian-security)
SECURITY=${SECURITY:-${MIRROR}-security}

# Nothing may stay mounted inside a root that is deleted (a bind-mounted /dev would be emptied).
unmount_all() {
  local m
  for m in $(findmnt -rn -o TARGET | grep -E "^$1/" | sort -r); do
    umount "$m" 2>/dev/null || umount -l "$m"
  done
}
remove_root() {
  unmount_all "$1"
  if findmnt -rn -o TARGET | grep -qE "^$1/"; then
    echo "fresh_machine: $1 still has mounts; not deleting it" >&2
    return 1
  fi
  rm -rf "$1"
}

in_root() {  # run a command in the chroot $root with a clean environment
  chroot "$root" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM="${TERM:-dumb}" \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$@"
}
mount_root() {
  mount -t proc proc "$root/proc"
  mount --bind /dev "$root/dev"
  mount --bind /dev/pts "$root/dev/pts"
  mount -t sysfs sysfs "$root/sys" 2>/dev/null || mount --bind /sys "$root/sys"
  cp /etc/resolv.conf "$root/etc/resolv.conf"
}
host_certificates() {  # this machine's CA bundle, and its local CAs for any update-ca-certificates
  mkdir -p "$root$(dirname "$CERT")"
  cp "$CERT" "$root$CERT"
  if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
    mkdir -p "$root/usr/local/share/ca-certificates"
    cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
  fi
}

# ---- the base root (cached): debootstrap, the apt sources of a Debian 12 install, the packages
stamp="minbase bookworm $MIRROR $SECURITY | $PACKAGES"
if [ ! -f "$BASE/.robotol-base" ] || [ "$(cat "$BASE/.robotol-base")" != "$stamp" ]; then
  t0=$(date +%s)
  command -v debootstrap >/dev/null || apt-get install -y debootstrap
  root=$BASE.new
  trap 'unmount_all "$root"' EXIT
  remove_root "$root"
  echo "fresh_machine: debootstrap --variant=minbase bookworm from $MIRROR (once; cached in $BASE)"
  debootstrap --variant=minbase bookworm "$root" "$MIRROR"
  cat > "$root/etc/apt/sources.list" <<EOF
deb $MIRROR bookworm main
deb $MIRROR bookworm-updates main
deb $SECURITY bookworm-security main
EOF
  # No daemon starts inside a chroot (package scripts ask policy-rc.d).
  printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"
  chmod 755 "$root/usr/sbin/policy-rc.d"
  mount_root
  host_certificates
  in_root apt-get update -qq
  in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $PACKAGES
  in_root apt-get clean
  unmount_all "$root"
  trap - EXIT
  echo "$stamp" > "$root/.robotol-base"
  remove_root "$BASE"
  mv "$root" "$BASE"
  echo "fresh_machine: base root made in $(( $(date +%s) - t0 )) s"
fi

# ---- this run: a copy of the base, a fresh clone, a fresh .venv
root=$RUN/root
mkdir -p "$RUN"
remove_root "$root"
cleanup() {
  unmount_all "$root"
  [ -n "${ROBOTOL_FRESH_KEEP:-}" ] || remove_root "$root"
}
trap cleanup EXIT
cp -a "$BASE" "$root"
host_certificates
cat > "$root/etc/pip.conf" <<EOF
[global]
cert = $CERT
EOF
index=$(env -u PIP_CONFIG_FILE pip config get global.index-url 2>/dev/null || true)
if [ -n "$index" ] && [[ $index != file:* ]]; then echo "index-url = $index" >> "$root/etc/pip.conf"; fi
git clone -q --no-checkout "$here" "$root/robotol"
git -C "$root/robotol" fetch -q "$here" "$commit"
git -C "$root/robotol" checkout -q --detach "$commit"
mount_root
echo "fresh_machine: $(git -C "$root/robotol" log -1 --format='%h %s' | cut -c1-90)"
echo "fresh_machine: Debian $(cat "$root/etc/debian_version"), $(in_root python3 -V), root $root"

status=0
step() {  # step NAME LOG COMMAND...: run in /robotol, timed, the output shown and logged
  local name=$1 log=$2 t0 t1 rc
  shift 2
  echo "== fresh_machine: $name"
  t0=$(date +%s.%N)
  set +e
  in_root bash -c 'cd /robotol && "$@"' bash "$@" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  t1=$(date +%s.%N)
  times+=("$(awk -v n="$name" -v a="$t0" -v b="$t1" -v rc="$rc" 'BEGIN { printf "%-32s %6.1f s  exit %d", n, b - a, rc }')")
  [ "$rc" -eq 0 ] || status=1
}
times=()
step "bash scripts/run.sh --headless" "$RUN/run.log" bash scripts/run.sh --headless
step "bash scripts/test.sh" "$RUN/test.log" bash scripts/test.sh

echo "== fresh_machine: summary ($commit)"
printf '%s\n' "${times[@]}"
grep -E '^Success:|^Found [0-9]+ error|[0-9]+ (passed|failed|errors?) ' "$RUN/test.log" | tail -5 || true
echo "logs: $RUN/run.log $RUN/test.log"
exit $status
