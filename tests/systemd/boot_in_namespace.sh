#!/usr/bin/env bash
# PID 1 of a fresh PID + mount + UTS namespace (started by systemd_unit_test.sh through unshare):
# hides everything systemd and the service write behind namespace-private mounts, then execs
# systemd. Nothing written here reaches the host: /run, /tmp and /var/tmp are fresh tmpfs, /etc
# and /var are overlays whose upper layers live in a tmpfs of this namespace.
#   boot_in_namespace.sh WORKDIR   (WORKDIR/units/* go to /run/systemd/system)
set -euo pipefail
work=$1
[[ $$ -eq 1 ]] || { echo "boot_in_namespace.sh: must run as PID 1 of a new PID namespace" >&2; exit 1; }

mount --make-rprivate /
mkdir -p "$work/ovl"
mount -t tmpfs -o mode=0755 tmpfs "$work/ovl"
for d in etc var; do
  mkdir -p "$work/ovl/$d-upper" "$work/ovl/$d-work"
  mount -t overlay overlay \
    -o "lowerdir=/$d,upperdir=$work/ovl/$d-upper,workdir=$work/ovl/$d-work" "/$d"
done
mount -t tmpfs -o mode=1777 tmpfs /var/tmp
# The host's persistent journal (same boot id) must not answer this boot's journalctl queries.
mkdir -p /var/log/journal
mount -t tmpfs -o mode=2755 tmpfs /var/log/journal
mount -t tmpfs -o mode=0755 tmpfs /run
mkdir -p /run/systemd/system /run/icewatch-test
mount --bind "$work" /run/icewatch-test
cp -a "$work/units/." /run/systemd/system/
mount -t tmpfs -o mode=1777 tmpfs /tmp
# Shared propagation as on a real host (systemd does this itself unless it detects a container,
# which it does here from /.dockerenv): LoadCredential= builds the credentials mount in a child
# namespace and moves it to /run/credentials/<unit>, which only propagates back through a shared
# /run. With private mounts the service sees an empty credentials directory.
mount --make-rshared /
exec /lib/systemd/systemd --system --unit=icewatch-test.target
