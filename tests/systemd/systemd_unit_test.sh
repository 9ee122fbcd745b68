#!/usr/bin/env bash
# The shipped systemd/icewatchd.service under a real systemd (PID 1 of a private PID + mount + UTS
# namespace, see boot_in_namespace.sh), with icewatchd against in-process fake cameras:
# Type=notify readiness, DynamicUser, StateDirectory, LoadCredential, reload with a broken config,
# Restart=on-failure after kill -9, the watchdog, a clean stop, `systemd-analyze security`.
#   systemd_unit_test.sh ICEWATCHD_BINARY UNIT_FILE
# Needs root with all capabilities (CI has them). If systemd cannot boot, the test fails.
# shellcheck disable=SC2016  # awk programs and remote commands are single-quoted on purpose
set -uo pipefail
bin=$(realpath -e "${1:?usage: systemd_unit_test.sh ICEWATCHD_BINARY UNIT_FILE}") || exit 1
unit=${2:?usage: systemd_unit_test.sh ICEWATCHD_BINARY UNIT_FILE}
here=$(cd "$(dirname "$0")" && pwd)
t0=$EPOCHREALTIME
sd_pid=""
unshare_pid=""
failures=0

since() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.2f", b - a }'; }
log() { printf '[%6ss] %s\n' "$(since "$t0")" "$*"; }
in_ns() { nsenter -t "$sd_pid" -m -p -- "$@"; }
prop() { in_ns systemctl show -p "$1" --value icewatchd.service; }
dump() {
  [[ -n $sd_pid ]] || return
  echo "--- systemctl status icewatchd ---"
  in_ns systemctl status --no-pager icewatchd.service 2>&1 | tail -n 20
  echo "--- journal (icewatchd) ---"
  in_ns journalctl --no-pager -u icewatchd.service 2>&1 | grep -v "Failed to parse system call" |
    tail -n 40
}
die() {
  echo "FAIL: $*" >&2
  dump
  exit 1
}
check() {  # check DESCRIPTION TEST-COMMAND...: a failed check is reported, the test goes on
  local what=$1
  shift
  if "$@"; then log "ok: $what"; else echo "FAIL: $what" >&2; failures=$((failures + 1)); fi
}
eq() { [[ $1 == "$2" ]] || { echo "  got '$1', expected '$2'" >&2; return 1; }; }
http_code() { curl -s -o /dev/null -w '%{http_code}' --max-time 3 "$@"; }
# Waits up to $1 seconds for the command to succeed.
wait_for() {
  local deadline=$(($(date +%s) + $1))
  shift
  local rc
  until "$@"; do
    rc=$?
    ((rc == 2)) && return 1  # the condition says it can never come true
    (($(date +%s) < deadline)) || return 1
    sleep 0.2
  done
}

[[ $(id -u) -eq 0 ]] || die "needs root (CI runs as root): uid $(id -u)"
[[ -x $bin ]] || die "icewatchd binary not executable: $bin"
[[ -f $unit ]] || die "unit file not found: $unit"
for tool in unshare nsenter setpriv curl pgrep /lib/systemd/systemd; do
  command -v "$tool" >/dev/null || die "missing tool: $tool"
done

work=$(mktemp -d /tmp/icewatch_systemd.XXXXXX)
cgroups_before=$(find /sys/fs/cgroup -mindepth 1 -type d 2>/dev/null | sort)
cleanup() {
  if [[ -n $sd_pid ]]; then kill -KILL "$sd_pid" 2>/dev/null; fi
  if [[ -n $unshare_pid ]]; then
    kill -KILL "$unshare_pid" 2>/dev/null  # its child, the namespace's PID 1, gets SIGKILL too
    wait "$unshare_pid" 2>/dev/null
  fi
  # systemd made cgroups in the host's hierarchies (there is no cgroup namespace): remove the ones
  # it created, deepest first, once the killed processes have left them.
  local new
  new=$(comm -13 <(echo "$cgroups_before") \
    <(find /sys/fs/cgroup -mindepth 1 -type d 2>/dev/null | sort) |
    grep -E '\.(slice|scope|service|mount|socket|swap)(/|$)' | awk '{ print length, $0 }' |
    sort -rn | cut -d' ' -f2-)
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    local left=""
    for d in $new; do [[ -d $d ]] && { rmdir "$d" 2>/dev/null || left=1; }; done
    [[ -z $left ]] && break
    sleep 0.2
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP PIPE

# --- the test site: unit, drop-in, config, credentials ---
free_port() {
  local p
  for _ in $(seq 50); do
    p=$((20000 + RANDOM % 40000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then echo "$p"; return 0; fi
  done
  return 1
}
port=$(free_port) || die "no free loopback port found"
token="systemd-test-token-$RANDOM$RANDOM"
mkdir -p "$work/units/icewatchd.service.d" "$work/etc" "$work/bin"
chmod 0755 "$work"  # the service's dynamic user runs the binary from here
cp "$unit" "$work/units/icewatchd.service"
# A copy the service can reach: the build tree may be under /tmp (a fresh tmpfs in the
# namespace) or under /home or /root (ProtectHome=yes). $work is /run/icewatch-test inside.
cp "$bin" "$work/bin/icewatchd"
ns_bin=/run/icewatch-test/bin/icewatchd
# Only what the test must change: the binary's path in every Exec*= line that names the installed
# /usr/local/bin/icewatchd, and a short watchdog. Hardening stays as shipped.
{
  echo "[Service]"
  grep -E '^Exec[A-Za-z]*=/usr/local/bin/icewatchd' "$unit" | cut -d= -f1 | sort -u | sed 's/$/=/'
  grep -E '^Exec[A-Za-z]*=/usr/local/bin/icewatchd' "$unit" | sed "s|=/usr/local/bin/icewatchd|=$ns_bin|"
  echo "WatchdogSec=5s"
} >"$work/units/icewatchd.service.d/test.conf"
grep -q "^ExecStart=$ns_bin " "$work/units/icewatchd.service.d/test.conf" ||
  die "$unit: no ExecStart=/usr/local/bin/icewatchd line to point at the built binary"
# Boot only journald (and what icewatchd.service itself pulls in); mask whatever would write to
# the host's kernel, /dev or clock, or start unrelated services.
cat >"$work/units/icewatch-test.target" <<'EOF'
[Unit]
Description=icewatch systemd test
DefaultDependencies=no
Wants=systemd-journald.service
# Only a reference: keeps icewatchd.service loaded once it stopped (otherwise it is garbage
# collected and `systemctl show` reports defaults instead of its Result and exit status).
After=icewatchd.service
EOF
for u in systemd-sysctl.service systemd-modules-load.service systemd-tmpfiles-setup-dev.service \
  systemd-tmpfiles-setup.service systemd-tmpfiles-clean.timer systemd-timesyncd.service \
  systemd-binfmt.service proc-sys-fs-binfmt_misc.automount systemd-remount-fs.service \
  systemd-random-seed.service systemd-pstore.service systemd-firstboot.service \
  systemd-machine-id-commit.service systemd-repart.service systemd-pcrphase.service \
  systemd-pcrphase-sysinit.service systemd-update-utmp.service systemd-sysusers.service \
  kmod-static-nodes.service systemd-hwdb-update.service ldconfig.service \
  systemd-journal-catalog-update.service systemd-update-done.service systemd-udevd.service \
  systemd-udev-trigger.service systemd-networkd.service systemd-resolved.service \
  dev-hugepages.mount dev-mqueue.mount sys-fs-fuse-connections.mount sys-kernel-config.mount \
  sys-kernel-debug.mount sys-kernel-tracing.mount apt-daily.timer apt-daily-upgrade.timer \
  dpkg-db-backup.timer e2scrub_all.timer e2scrub_reap.service fstrim.timer man-db.timer \
  getty@.service console-getty.service postgresql.service postgresql@.service; do
  ln -s /dev/null "$work/units/$u"
done
lens='{"width_px": 1920, "height_px": 1080, "pixel_um": 2.9, "zoom_curve_mm": [[0, 4.8], [1, 120]]}'
timeouts='{"steady_s": 0.05, "move_s": 3, "frame_s": 1, "backoff_max_s": 2}'
station() {
  echo "{\"name\": \"$1\", \"cameras\": {\"cam-west\": {\"pan_deg\": $2, \"tilt_deg\": 4, \"zoom\": 0.1},"
  echo "                                 \"cam-east\": {\"pan_deg\": -$2, \"tilt_deg\": 4, \"zoom\": 0.1}}}"
}
cat >"$work/etc/icewatch.json" <<EOF
{
  "format": "icewatchd-config/1",
  "site": {"origin": {"lat_deg": 41.2, "lon_deg": 116.6, "h_m": 1450}, "surface": {"up_m": 0.0},
           "shoreline_enu": [[-150, -100], [150, -100], [150, 100], [-150, 100]]},
  "cameras": [
    {"id": "cam-west", "driver": "fake", "url": "fake://?move_ms=20", "username": "icewatch",
     "credential": "cam-west-password", "position": {"enu": [-90, -125, 8.2]},
     "lens": $lens, "timeouts": $timeouts},
    {"id": "cam-east", "driver": "fake", "url": "fake://?move_ms=20", "username": "icewatch",
     "credential": "cam-east-password", "position": {"enu": [90, -125, 8.2]},
     "lens": $lens, "timeouts": $timeouts}],
  "patrols": [{"name": "sweep", "schedule": {"interval_s": 2},
               "stations": [$(station s1 20), $(station s2 40)]}],
  "storage": {"database": "\${STATE_DIRECTORY}/icewatch.db", "image_dir": "\${STATE_DIRECTORY}/images"},
  "api": {"bind": "127.0.0.1", "port": $port, "token_file": "\${CREDENTIALS_DIRECTORY}/api-token"},
  "measurement": {"method": "fixed", "fixed_area_m2": 21000},
  "logging": {"level": "info"}
}
EOF
check_config() {
  STATE_DIRECTORY=/var/lib/icewatch CREDENTIALS_DIRECTORY=/run/credentials/icewatchd.service \
    "$bin" --check-config "$work/etc/icewatch.json" 2>&1
}
check_config >/dev/null || die "test config invalid: $(check_config)"

# --- boot systemd ---
# SIGKILL reaches the namespace's PID 1 even if this script is killed without running its trap:
# unshare dies with this shell (pdeathsig) and takes its child, systemd, with it (--kill-child).
setpriv --pdeathsig KILL unshare --pid --kill-child=SIGKILL --mount --uts --mount-proc \
  --propagation private "$here/boot_in_namespace.sh" "$work" >"$work/boot.log" 2>&1 &
unshare_pid=$!
booted() {
  kill -0 "$unshare_pid" 2>/dev/null || return 2  # the namespace's PID 1 is gone
  sd_pid=$(pgrep -P "$unshare_pid" -x systemd | head -n 1)
  [[ -n $sd_pid ]] && [[ $(in_ns systemctl is-system-running 2>/dev/null) =~ ^(running|degraded)$ ]]
}
wait_for 30 booted || {
  echo "--- boot log ---"
  cat "$work/boot.log"
  die "systemd did not boot in a private PID namespace within 30 s (unshare pid $unshare_pid)"
}
log "systemd $(in_ns systemctl --version | head -n 1 | cut -d' ' -f2) booted as PID 1 of a namespace (host pid $sd_pid): $(in_ns systemctl is-system-running 2>&1)"

# The config and credentials at the paths the unit names (/etc is an overlay in the namespace).
in_ns bash -c "set -e
  mkdir -p /etc/icewatch/credentials
  cp /run/icewatch-test/etc/icewatch.json /etc/icewatch/icewatch.json
  umask 077
  echo west-secret > /etc/icewatch/credentials/cam-west-password
  echo east-secret > /etc/icewatch/credentials/cam-east-password
  echo $token > /etc/icewatch/credentials/api-token
  systemctl daemon-reload" || die "cannot install the test config in the namespace"

# --- 1. start: returns only once READY=1 was sent, i.e. the API listens ---
start_t=$EPOCHREALTIME
timeout 70 nsenter -t "$sd_pid" -m -p -- systemctl start icewatchd.service ||
  die "systemctl start icewatchd failed"
readyz=$(curl -s --max-time 3 "http://127.0.0.1:$port/readyz")
log "systemctl start returned after $(since "$start_t") s; /readyz: $readyz"
check "/readyz answers ready right after systemctl start" grep -q '"ready":true' <<<"$readyz"
check "ActiveState=active" eq "$(prop ActiveState)" active
check "SubState=running" eq "$(prop SubState)" running
check "NRestarts=0" eq "$(prop NRestarts)" 0
check "WatchdogUSec=5s (drop-in)" eq "$(prop WatchdogUSec)" 5s
main_pid=$(prop MainPID)
check "MainPID set" test "$main_pid" -gt 0
uid=$(in_ns awk '/^Uid:/ { print $2 }' "/proc/$main_pid/status")
log "MainPID $main_pid runs as uid $uid ($(in_ns awk '/^Gid:/ { print "gid " $2 }' "/proc/$main_pid/status"))"
check "runs as a dynamic user (uid in 61184..65519), not root" \
  test "${uid:-0}" -ge 61184 -a "${uid:-0}" -le 65519
db_owner=$(in_ns stat -c %u /var/lib/private/icewatch/icewatch.db 2>/dev/null)
check "StateDirectory holds the database, owned by the service uid" eq "$db_owner" "$uid"
check "/var/lib/icewatch is the StateDirectory link" \
  eq "$(in_ns readlink /var/lib/icewatch)" private/icewatch
for cred in cam-west-password cam-east-password api-token; do
  got=$(in_ns setpriv --reuid="$uid" --regid="$uid" --clear-groups \
    cat "/run/credentials/icewatchd.service/$cred" 2>&1)
  case $cred in
    cam-west-password) want=west-secret ;; cam-east-password) want=east-secret ;; *) want=$token ;;
  esac
  check "LoadCredential $cred readable by the service user" eq "$got" "$want"
done
check "write endpoint without token: 401" eq \
  "$(http_code -d '' "http://127.0.0.1:$port/api/v1/patrols/sweep/run")" 401
check "write endpoint with a wrong token: 403" eq "$(http_code -d '' \
  -H "Authorization: Bearer not-$token" "http://127.0.0.1:$port/api/v1/patrols/sweep/run")" 403
# 409 is a patrol already running (every 2 s): the token was accepted all the same.
code=$(http_code -d '' -H "Authorization: Bearer $token" "http://127.0.0.1:$port/api/v1/patrols/sweep/run")
check "write endpoint with the LoadCredential api-token: 202 (or 409 busy)" \
  grep -qE '^(202|409)$' <<<"$code"
# The hardening is in force, not silently dropped: no capabilities, no_new_privs, a seccomp
# filter, and its own mount and user namespaces (ProtectSystem=/PrivateTmp=/PrivateUsers=).
status=$(in_ns cat "/proc/$main_pid/status")
check "CapabilityBoundingSet= empty (CapBnd 0)" eq "$(awk '/^CapBnd:/ { print $2 }' <<<"$status")" \
  0000000000000000
check "CapEff 0" eq "$(awk '/^CapEff:/ { print $2 }' <<<"$status")" 0000000000000000
check "NoNewPrivileges=yes" eq "$(awk '/^NoNewPrivs:/ { print $2 }' <<<"$status")" 1
check "SystemCallFilter= (seccomp mode 2)" eq "$(awk '/^Seccomp:/ { print $2 }' <<<"$status")" 2
for ns in mnt user uts; do
  check "own $ns namespace" test "$(in_ns readlink "/proc/$main_pid/ns/$ns")" != \
    "$(in_ns readlink /proc/1/ns/$ns)"
done
check "ProtectSystem=strict: /usr is read-only for the service" bash -c \
  "nsenter -t $sd_pid -p -m -- awk '\$5 == \"/usr\" || \$5 == \"/\" { print \$6 }' /proc/$main_pid/mountinfo |
   grep -q '^ro'"
wd_pid=$main_pid
wd_start=$(date +%s)
wd_first=$(prop WatchdogTimestampMonotonic)

# --- 2. reload with a broken config: rejected, still active and serving ---
in_ns bash -c 'printf "{\"site\": [1, 2" > /etc/icewatch/icewatch.json'
in_ns systemctl reload icewatchd.service || die "systemctl reload returned $?"
# At priority err: icewatchd prefixes its lines with "<N>" for journald under JOURNAL_STREAM.
rejected() {
  in_ns journalctl --no-pager -p err -u icewatchd.service |
    grep -q "icewatchd\[$main_pid\]: \[error\] reload: .* rejected, keeping the running config"
}
check "journal shows the rejected reload (priority err)" wait_for 5 rejected
check "info lines stay at priority info" bash -c "! nsenter -t $sd_pid -m -p -- \
  journalctl --no-pager -p warning -u icewatchd.service | grep -q 'api listening'"
check "still active after the broken reload" eq "$(prop ActiveState)" active
check "same MainPID after the broken reload" eq "$(prop MainPID)" "$main_pid"
check "/readyz 200 after the broken reload" eq "$(http_code "http://127.0.0.1:$port/readyz")" 200
in_ns cp /run/icewatch-test/etc/icewatch.json /etc/icewatch/icewatch.json

# --- 3. the watchdog is pinged: the service outlives 2x WatchdogSec, pings keep arriving ---
have_measurement() { [[ $(http_code "http://127.0.0.1:$port/api/v1/ice/latest") == 200 ]]; }
check "a patrol lands a measurement" wait_for 15 have_measurement
while (($(date +%s) - wd_start < 11)); do sleep 0.5; done
wd_last=$(prop WatchdogTimestampMonotonic)
log "watchdog pings: WatchdogTimestampMonotonic $wd_first -> $wd_last after $(($(date +%s) - wd_start)) s"
check "watchdog pings keep arriving" test "$wd_last" -gt "$wd_first"
check "same MainPID after > 2x WatchdogSec" eq "$(prop MainPID)" "$wd_pid"
check "NRestarts still 0 after > 2x WatchdogSec" eq "$(prop NRestarts)" 0

# --- 4. kill -9: Restart=on-failure brings it back, every committed row kept ---
ids() { curl -s --max-time 3 "http://127.0.0.1:$port/api/v1/ice?limit=1000" | grep -o '"id":[0-9]*' | sort -u; }
rows_before=$(ids)
in_ns kill -9 "$main_pid"
restarted() { [[ $(prop NRestarts) == 1 && $(prop ActiveState) == active && $(prop SubState) == running ]]; }
kill_t=$EPOCHREALTIME
check "Restart=on-failure restarts after kill -9 (RestartSec=10s)" wait_for 30 restarted
log "restarted after $(since "$kill_t") s: MainPID $(prop MainPID), NRestarts $(prop NRestarts)"
check "a new MainPID after the restart" test "$(prop MainPID)" != "$main_pid"
check "serves again after the restart" eq "$(http_code "http://127.0.0.1:$port/readyz")" 200
rows_after=$(ids)
lost=$(comm -23 <(echo "$rows_before") <(echo "$rows_after"))
log "measurements before kill -9: $(echo "$rows_before" | grep -c id), after restart: $(echo "$rows_after" | grep -c id)"
check "at least one measurement before kill -9" test -n "$rows_before"
check "every measurement committed before kill -9 is kept" test -z "$lost"

# --- 5. systemd-analyze security against the running unit ---
security=$(in_ns systemd-analyze security --no-pager icewatchd.service 2>&1)
exposure=$(grep -o 'Overall exposure level for icewatchd.service: [0-9.]* [A-Z]*' <<<"$security")
echo "$security" | grep -E '^(✗|\s*✗)' | sed 's/^/  /'
log "systemd-analyze security icewatchd.service (running unit): ${exposure:-no exposure line}"
check "systemd-analyze security prints an exposure" test -n "$exposure"
check "exposure <= 2.0 (hardening kept)" \
  test "$(echo "${exposure##*: }" | cut -d' ' -f1 | sed 's/^$/99/' | awk '{ print ($1 <= 2.0) }')" = 1

# --- 6. stop: clean exit 0 within TimeoutStopSec ---
stop_t=$EPOCHREALTIME
timeout 30 nsenter -t "$sd_pid" -m -p -- systemctl stop icewatchd.service || die "systemctl stop failed"
stop_s=$(since "$stop_t")
log "systemctl stop took $stop_s s (TimeoutStopSec=$(prop TimeoutStopUSec))"
check "stop within TimeoutStopSec (15 s)" awk -v s="$stop_s" 'BEGIN { exit !(s < 15) }'
check "Result=success" eq "$(prop Result)" success
check "ExecMainStatus=0" eq "$(prop ExecMainStatus)" 0
check "ExecMainCode=1 (exited)" eq "$(prop ExecMainCode)" 1
check "ActiveState=inactive" eq "$(prop ActiveState)" inactive
check "journal shows a clean stop" bash -c \
  "nsenter -t $sd_pid -m -p -- journalctl --no-pager -u icewatchd.service | grep -q 'stopped cleanly'"

# --- 7. an invalid config never starts it, and is not restarted (RestartPreventExitStatus=2) ---
in_ns bash -c 'printf "{\"site\": [1, 2" > /etc/icewatch/icewatch.json'
if timeout 30 nsenter -t "$sd_pid" -m -p -- systemctl start icewatchd.service 2>/dev/null; then
  check "systemctl start fails with an invalid config" false
fi
log "start with an invalid config: $(prop ActiveState)/$(prop SubState), exit $(prop ExecMainStatus), NRestarts $(prop NRestarts)"
check "invalid config: ActiveState=failed" eq "$(prop ActiveState)" failed
check "invalid config: SubState=failed (no auto-restart scheduled)" eq "$(prop SubState)" failed
check "invalid config: ExecMainStatus=2" eq "$(prop ExecMainStatus)" 2
check "invalid config: the API does not answer" eq "$(http_code "http://127.0.0.1:$port/healthz")" 000
check "invalid config: the reason is in the journal at priority err" bash -c \
  "nsenter -t $sd_pid -m -p -- journalctl --no-pager -p err -u icewatchd.service | grep -q 'invalid config'"

echo "--- journal: warnings and errors about icewatchd.service ---"
in_ns journalctl --no-pager -p warning -u icewatchd.service | grep -v "Failed to parse system call"
[[ -n ${ICEWATCH_SYSTEMD_JOURNAL:-} ]] && in_ns journalctl --no-pager -b >"$ICEWATCH_SYSTEMD_JOURNAL"

if ((failures > 0)); then
  dump
  echo "FAIL: $failures check(s) failed" >&2
  exit 1
fi
log "PASS"
