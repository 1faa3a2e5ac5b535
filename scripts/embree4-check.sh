#!/usr/bin/env bash
# Proves that snell builds and passes its backend-agreement tests against
# Intel Embree 4, on a host that only has Embree 3 (Debian 12).
#
# It keeps a Debian 13 (trixie) chroot with trixie's libembree-dev (Embree 4.3)
# in a cache directory, bind-mounts the host's Rust toolchain (read-only), the
# repository (read-only) and the assets (read-only) into it, and runs, inside:
#
#   cargo build --release
#   cargo run   --release -- info                      (must report "Embree 4.")
#   cargo test  --release --test tests --no-run CARGO_ARGS
#   cargo test  --release --test tests CARGO_ARGS     (default CARGO_ARGS: agreement)
#
# and fails unless `info` says "Embree 4.", the binary links libembree4.so, and
# at least one test passed.
#
# Usage:
#   bash scripts/embree4-check.sh [-- CARGO_ARGS...]   build + test in the chroot
#   bash scripts/embree4-check.sh --clean              remove the cached chroot
#   bash scripts/embree4-check.sh --help
#
# Environment:
#   SNELL_CHROOT         chroot directory (default /var/cache/snell/trixie-embree4);
#                        DIR.tmp is used while creating it, DIR.lock serialises runs.
#   SNELL_ASSETS         host assets directory (default REPO/../shared/assets; a
#                        relative value is taken relative to the repository). It is
#                        mounted read-only at the same absolute path in the chroot.
#   SNELL_MIRROR         Debian mirror (default: the host's own Debian mirror from
#                        /etc/apt/sources.list*, else http://deb.debian.org/debian).
#   SNELL_ALLOW_NO_TESTS=1  do not fail when the test filter matches no test.
#   SNELL_NO_UNSHARE=1   mount in the host's mount namespace instead of a private one.
#   SNELL_LOCK_TIMEOUT   seconds to wait for another run to finish (default 1800).
#
# Needs root, debootstrap, util-linux (unshare, mount, findmnt, flock), rustup
# or a Rust toolchain on PATH. Takes ~1.3 GB of disk for the chroot plus the
# target directory inside it (/root/target-embree4 in the chroot).
#
# Safety: every mount is unmounted on exit, error, INT, TERM and HUP (reverse
# order, then a sweep of anything left below the chroot, lazy as a last
# resort), and checked with findmnt. By default the mounts live in a private
# mount namespace (unshare), so even a SIGKILL cannot leave them behind on the
# host. The toolchain, repository and assets are mounted read-only, and no
# chroot directory is ever removed while anything is mounted below it.

# The cleanup functions are only reached through traps:
# shellcheck disable=SC2317
set -euo pipefail
shopt -s nullglob
export LC_ALL=C

readonly SUITE=trixie
readonly PACKAGES=(libembree-dev libclang-dev pkg-config gcc g++ libc6-dev ca-certificates)
# Bump when the way the chroot is built changes, so old chroots are rebuilt.
readonly STAMP_FORMAT=1
readonly STAMP_NAME=.snell-embree4-complete
readonly MARKER_NAME=.snell-embree4-chroot
readonly IN_TOOLCHAIN=/opt/rust           # where the host toolchain appears in the chroot
readonly IN_CARGO_HOME=/root/.cargo       # chroot-local CARGO_HOME (registry cache persists)
readonly IN_TARGET=/root/target-embree4   # chroot-local target dir; the host's target/ is untouched
readonly IN_HOST_CA=/run/snell/host-ca.crt # the host's CA bundle (it may trust a TLS proxy)

PROG=embree4-check
say() { printf '%s: %s\n' "$PROG" "$*" >&2; }
die() {
    FAIL_REASON=$*
    # In a $(...) subshell the EXIT trap does not run: say it here.
    ((BASH_SUBSHELL == 0)) || say "FAIL: $*"
    exit 1
}

usage() {
    awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"
}

# ---------------------------------------------------------------- arguments --
MODE=check
CARGO_ARGS=()
if (($# > 0)); then
    case $1 in
        --clean) MODE=clean; shift ;;
        -h | --help) usage; exit 0 ;;
        --) shift; CARGO_ARGS=("$@"); set -- ;;
        *) printf '%s: unknown argument %q (see --help)\n' "$PROG" "$1" >&2; exit 2 ;;
    esac
    (($# == 0)) || { printf '%s: unexpected arguments after %s\n' "$PROG" "$MODE" >&2; exit 2; }
fi
((${#CARGO_ARGS[@]} > 0)) || CARGO_ARGS=(agreement)

[[ $(id -u) == 0 ]] || { say "FAIL: must run as root (debootstrap, mount, chroot)"; exit 1; }

# ------------------------------------------------ private mount namespace --
# Re-exec inside a private mount namespace: mounts made there are invisible to
# the host and disappear with the last process using them, whatever happens.
if [[ -z ${SNELL_EMBREE4_IN_NS:-} && -z ${SNELL_NO_UNSHARE:-} && $MODE == check ]]; then
    if unshare --mount --propagation private true 2>/dev/null; then
        export SNELL_EMBREE4_IN_NS=1
        exec unshare --mount --propagation private -- "$BASH" "${BASH_SOURCE[0]}" -- "${CARGO_ARGS[@]}"
    fi
    say "note: cannot unshare a mount namespace; mounting in the host namespace"
fi

# --------------------------------------------------------- state and traps --
FAIL_REASON=
PHASE=setup
MOUNTS=()           # mount points we made, in order
CHILD_PID=          # the running long command (a session/process group leader)
LOG_DIR=
declare -A PHASE_TIME=()
PHASE_ORDER=()
PHASE_START=
CHROOT_STATE=
SUCCESS_LINE=
OWN_CHROOT=         # set once we hold the lock and found the chroot idle; before that
                    # cleanup touches nothing but our own mounts (there are none yet)

elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

phase_begin() {
    PHASE=$1
    PHASE_START=$EPOCHREALTIME
    say "==> $PHASE"
}
phase_end() {
    local t
    t=$(elapsed "$PHASE_START" "$EPOCHREALTIME")
    PHASE_TIME[$PHASE]=$t
    PHASE_ORDER+=("$PHASE")
    say "<== $PHASE: ${t} s"
}

# Absolute mount targets strictly below $1, deepest first. Paths are validated to
# contain no whitespace, so the raw (escaped) output needs no unescaping.
mounts_below() {
    local root=$1
    {
        findmnt -rn -o TARGET 2>/dev/null || true
        awk '{ print $2 }' /proc/self/mounts
    } | awk -v r="$root/" 'index($0, r) == 1' | sort -ru
}

is_mounted() { mountpoint -q -- "$1" 2>/dev/null || grep -qF " $1 " /proc/self/mounts; }

umount_one() {
    local t=$1 i
    is_mounted "$t" || return 0
    for i in 1 2 3; do
        umount -- "$t" 2>/dev/null || umount -R -- "$t" 2>/dev/null || true
        is_mounted "$t" || return 0
        sleep 1
    done
    say "warning: $t is busy; detaching it lazily"
    umount -R -l -- "$t" 2>/dev/null || umount -l -- "$t" 2>/dev/null || true
    ! is_mounted "$t"
}

# Processes whose root directory is $1 or below (i.e. running inside the chroot).
procs_in() {
    local root=$1 p r
    for p in /proc/[0-9]*; do
        r=$(readlink "$p/root" 2>/dev/null) || continue
        [[ $r == "$root" || $r == "$root"/* ]] && printf '%s\n' "${p#/proc/}"
    done
    return 0
}

kill_procs_in() {
    local root=$1 sig i pids
    for sig in TERM KILL; do
        mapfile -t pids < <(procs_in "$root")
        ((${#pids[@]} > 0)) || return 0
        say "stopping ${#pids[@]} process(es) still running in $root (SIG$sig)"
        kill -s "$sig" "${pids[@]}" 2>/dev/null || true
        for i in $(seq 50); do
            mapfile -t pids < <(procs_in "$root")
            ((${#pids[@]} > 0)) || return 0
            sleep 0.1
        done
    done
    return 0
}

stop_child() {
    [[ -n $CHILD_PID ]] || return 0
    local i
    kill -s TERM -- "-$CHILD_PID" "$CHILD_PID" 2>/dev/null || true
    for i in $(seq 50); do
        kill -0 "$CHILD_PID" 2>/dev/null || break
        sleep 0.1
    done
    kill -s KILL -- "-$CHILD_PID" "$CHILD_PID" 2>/dev/null || true
    wait "$CHILD_PID" 2>/dev/null || true
    CHILD_PID=
}

# Unmounts what we mounted (reverse order), then anything else left below the
# chroot directories (e.g. by an interrupted debootstrap). Returns non-zero if
# something is still mounted.
unmount_all() {
    local i t left=()
    for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do
        umount_one "${MOUNTS[i]}" || true
    done
    MOUNTS=()
    for t in "${DIR:-}" "${TMP_DIR:-}"; do
        [[ -n $t ]] || continue
        while IFS= read -r m; do umount_one "$m" || true; done < <(mounts_below "$t")
        while IFS= read -r m; do left+=("$m"); done < <(mounts_below "$t")
    done
    if ((${#left[@]} > 0)); then
        say "DANGER: still mounted: ${left[*]} -- do not delete the chroot; unmount these by hand"
        return 1
    fi
    return 0
}

print_timings() {
    local p line=
    ((${#PHASE_ORDER[@]} > 0)) || [[ -n $PHASE_START ]] || return 0
    for p in "${PHASE_ORDER[@]}"; do line+=" $p=${PHASE_TIME[$p]}s"; done
    if [[ -n $PHASE_START && -z ${PHASE_TIME[$PHASE]:-} ]]; then   # the phase that did not finish
        line+=" $PHASE=$(elapsed "$PHASE_START" "$EPOCHREALTIME")s(unfinished)"
    fi
    say "timings:$line${CHROOT_STATE:+ ($CHROOT_STATE)}"
}

on_exit() {
    local rc=$?
    set +e
    trap '' INT TERM HUP
    stop_child
    if [[ -z $OWN_CHROOT ]]; then
        for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do umount_one "${MOUNTS[i]}"; done
    else
        kill_procs_in "$DIR"
        kill_procs_in "$TMP_DIR"
        if ! unmount_all; then
            ((rc != 0)) || rc=1
            FAIL_REASON="mounts left below the chroot after cleanup${FAIL_REASON:+ (after: $FAIL_REASON)}"
        else
            say "cleanup done: findmnt shows nothing mounted below $DIR or $TMP_DIR"
        fi
    fi
    [[ -n $LOG_DIR ]] && rm -rf -- "$LOG_DIR"
    print_timings
    if ((rc == 0)); then
        [[ -n $SUCCESS_LINE ]] && say "$SUCCESS_LINE"
    else
        say "FAIL: ${FAIL_REASON:-unexpected error in phase $PHASE (exit $rc)${LAST_ERR:+ at $LAST_ERR}}"
    fi
    exit "$rc"
}

on_signal() {
    trap '' INT TERM HUP
    FAIL_REASON="interrupted by SIG$1 during phase $PHASE"
    say "caught SIG$1, cleaning up"
    exit "$2"
}

LAST_ERR=
set -E
trap 'LAST_ERR="line $LINENO: $BASH_COMMAND"' ERR
trap on_exit EXIT
trap 'on_signal INT 130' INT
trap 'on_signal TERM 143' TERM
trap 'on_signal HUP 129' HUP

# Runs a command in its own session (so the whole tree can be killed) with no
# stdin, and waits in a way that lets the signal traps run immediately.
# With a first argument --log FILE, stdout is also copied to FILE.
run_bg() {
    local log=
    if [[ $1 == --log ]]; then log=$2; shift 2; fi
    if [[ -n $log ]]; then
        # shellcheck disable=SC2016 # expanded by the inner bash
        setsid bash -c 'set -o pipefail; log=$1; shift; "$@" | tee -- "$log"' _ "$log" "$@" </dev/null &
    else
        setsid "$@" </dev/null &
    fi
    CHILD_PID=$!
    local rc=0
    wait "$CHILD_PID" || rc=$?
    CHILD_PID=
    return "$rc"
}

# ------------------------------------------------------------------ paths --
canon() { realpath -m -- "$1"; }
REPO=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")/.." && pwd -P)
DIR=$(canon "${SNELL_CHROOT:-/var/cache/snell/trixie-embree4}")
TMP_DIR=$DIR.tmp
LOCK=$DIR.lock

valid_path() { [[ $1 =~ ^/[A-Za-z0-9._/+@:-]+$ ]]; }
inside() { [[ $1 == "$2" || $1 == "$2"/* ]]; }   # $1 is $2 or below it

valid_path "$DIR" || die "SNELL_CHROOT=$DIR: only absolute paths of [A-Za-z0-9._/+@:-] are allowed"
[[ $DIR == /*/*/* ]] || die "SNELL_CHROOT=$DIR is too close to / (need at least 3 path components)"
valid_path "$REPO" || die "repository path $REPO contains characters this script does not handle"
[[ -f $REPO/Cargo.toml ]] || die "no Cargo.toml in $REPO"

# Host Rust toolchain: the sysroot of the toolchain rustup picks for this repo.
SYSROOT=
if command -v rustc >/dev/null 2>&1; then
    SYSROOT=$(cd "$REPO" && rustc --print sysroot 2>/dev/null) || SYSROOT=
fi
HOST_RUSTUP_HOME=$(rustup show home 2>/dev/null || printf '%s' "${RUSTUP_HOME:-${HOME:-/root}/.rustup}")
HOST_CARGO_HOME=${CARGO_HOME:-}
if [[ -z $HOST_CARGO_HOME ]]; then
    cargo_bin=$(command -v cargo 2>/dev/null || true)
    if [[ $cargo_bin == */bin/cargo ]]; then HOST_CARGO_HOME=${cargo_bin%/bin/cargo}; else HOST_CARGO_HOME=${HOME:-/root}/.cargo; fi
fi
HOST_RUSTUP_HOME=$(canon "$HOST_RUSTUP_HOME")
HOST_CARGO_HOME=$(canon "$HOST_CARGO_HOME")

ASSETS=${SNELL_ASSETS:-../shared/assets}
[[ $ASSETS == /* ]] || ASSETS=$REPO/$ASSETS
ASSETS=$(canon "$ASSETS")

# The chroot directory must not contain (or be inside) anything of the host's
# that gets mounted or that matters: deleting it must only ever delete the chroot.
for p in / /var /var/cache /usr /etc /root /home /tmp "${HOME:-/root}" "$REPO" "$ASSETS" "$HOST_RUSTUP_HOME" "$HOST_CARGO_HOME" ${SYSROOT:+"$SYSROOT"}; do
    p=$(canon "$p")
    inside "$p" "$DIR" && die "SNELL_CHROOT=$DIR contains $p; refusing"
    [[ $p == / || $p == /var || $p == /var/cache || $p == /tmp ]] && continue
    inside "$DIR" "$p" && die "SNELL_CHROOT=$DIR is inside $p; refusing"
done
if [[ -e $DIR ]] && mountpoint -q -- "$DIR"; then
    die "SNELL_CHROOT=$DIR is itself a mount point; use a subdirectory of it"
fi

# Exits (refuses) if anything is mounted below $1 or a process runs inside it.
# Such mounts are not ours (they predate this run): a crashed run in the host
# namespace, or someone using the chroot by hand. We never guess; we stop.
assert_idle() {
    local d=$1 what=$2 left table procs
    left=$(mounts_below "$d")
    # A second, independent look (no pipe into grep -q: with pipefail, grep
    # exiting early could turn a match into "no match").
    table=$(findmnt -rn -o TARGET) || die "findmnt failed; refusing to $what"
    table+=$'\n'$(</proc/self/mounts)
    if [[ -n $left || $'\n'$table == *$'\n'"$d/"* || $table == *" $d/"* ]]; then
        die "refusing to $what: something is mounted below $d (${left//$'\n'/ }); check, then umount -R each of them"
    fi
    procs=$(procs_in "$d")
    [[ -z $procs ]] || die "refusing to $what: process(es) ${procs//$'\n'/ } run inside $d"
}

# Removes a chroot directory, but only if nothing is mounted below it and no
# process runs in it, and without leaving its filesystem (so even a mount that
# appeared after the check, such as /dev or /proc, cannot be descended into).
safe_rm_tree() {
    local d=$1
    [[ $d == "$DIR" || $d == "$TMP_DIR" ]] || die "internal: refusing to remove $d"
    [[ -e $d || -L $d ]] || return 0
    [[ -d $d && ! -L $d ]] || die "$d is not a directory; remove it by hand"
    if [[ $d == "$DIR" && ! -e $d/$MARKER_NAME && ! -e $d/$STAMP_NAME ]]; then
        die "$d has no $MARKER_NAME marker, so it was not made by this script; refusing to delete it"
    fi
    assert_idle "$d" "delete $d"
    say "removing $d"
    rm -rf --one-file-system -- "$d"
    [[ ! -e $d ]] || die "could not remove all of $d"
}

# ------------------------------------------------------------------- lock --
mkdir -p -- "$(dirname -- "$DIR")"
exec 9>"$LOCK"
if ! flock -n 9; then
    say "another embree4-check run holds $LOCK; waiting (up to ${SNELL_LOCK_TIMEOUT:-1800} s)"
    # In the background so that INT/TERM are handled at once; the lock belongs
    # to the shared open file, so it stays held after flock(1) exits.
    flock -w "${SNELL_LOCK_TIMEOUT:-1800}" 9 &
    wait $! || die "timed out waiting for $LOCK"
fi

if [[ $MODE == clean ]]; then
    PHASE=clean
    safe_rm_tree "$TMP_DIR"
    safe_rm_tree "$DIR"
    SUCCESS_LINE="removed the cached chroot $DIR"
    exit 0
fi

# -------------------------------------------------------------- preflight --
assert_idle "$DIR" "use $DIR"
assert_idle "$TMP_DIR" "use $TMP_DIR"
OWN_CHROOT=1   # from here on, whatever gets mounted below the chroot is ours to undo

[[ -n $SYSROOT && -x $SYSROOT/bin/cargo && -x $SYSROOT/bin/rustc ]] ||
    die "no host Rust toolchain with cargo found (rustc --print sysroot in $REPO gave '${SYSROOT:-nothing}')"
SYSROOT=$(canon "$SYSROOT")
valid_path "$SYSROOT" || die "toolchain path $SYSROOT contains characters this script does not handle"
command -v debootstrap >/dev/null || die "debootstrap is not installed (apt-get install -y debootstrap)"
valid_path "$ASSETS" || die "assets path $ASSETS contains characters this script does not handle"
if [[ ! -d $ASSETS ]]; then
    say "warning: assets directory $ASSETS does not exist; tests that load assets will fail"
fi
say "repo $REPO; chroot $DIR; toolchain $SYSROOT ($("$SYSROOT/bin/cargo" --version))"
say "mount namespace: $([[ -n ${SNELL_EMBREE4_IN_NS:-} ]] && echo private || echo host); cargo args: ${CARGO_ARGS[*]}"

HOST_CA=$(canon "${SSL_CERT_FILE:-/etc/ssl/certs/ca-certificates.crt}")
[[ -f $HOST_CA && -r $HOST_CA ]] || HOST_CA=

detect_mirror() {
    local f uri=
    [[ -n ${SNELL_MIRROR:-} ]] && { printf '%s\n' "${SNELL_MIRROR%/}"; return; }
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [[ -r $f ]] || continue
        uri=$(sed -nE 's/^[[:space:]]*deb[[:space:]]+(\[[^]]*\][[:space:]]+)?([a-z+]+:\/\/[^[:space:]]+).*/\2/p' "$f" |
            grep -E '/debian/?$' | head -n1) || true
        [[ -n $uri ]] && break
    done
    if [[ -z $uri ]]; then
        for f in /etc/apt/sources.list.d/*.sources; do
            [[ -r $f ]] || continue
            uri=$(sed -nE 's/^URIs:[[:space:]]*//p' "$f" | tr ' ' '\n' | grep -E '^[a-z+]+://.*/debian/?$' | head -n1) || true
            [[ -n $uri ]] && break
        done
    fi
    printf '%s\n' "${uri:-http://deb.debian.org/debian}" | sed 's:/*$::'
}

# ---------------------------------------------------------------- mounting --
# Target path inside a chroot root; refuses paths that resolve outside it
# (e.g. through an absolute symlink inside the chroot).
chroot_path() {
    local root=$1 inner=$2 full
    full=$(canon "$root$inner")
    inside "$full" "$root" || die "$root$inner resolves outside the chroot ($full)"
    printf '%s\n' "$full"
}

do_mount() {   # do_mount TARGET MOUNT-ARGS...
    local target=$1
    shift
    mount "$@" "$target" || die "mount $* $target failed"
    MOUNTS+=("$target")
}

# bind_mount ro|rw SRC ROOT INNER
bind_mount() {
    local mode=$1 src=$2 root=$3 inner=$4 target
    # A file mount point that is a symlink (e.g. etc/resolv.conf) is replaced by a plain file.
    [[ ! -d $src && -L $root$inner ]] && rm -f -- "$root$inner"
    target=$(chroot_path "$root" "$inner")
    if [[ -d $src ]]; then mkdir -p -- "$target"; else
        mkdir -p -- "$(dirname -- "$target")"
        [[ -f $target && ! -L $target ]] || { rm -f -- "$target"; : >"$target"; }
    fi
    do_mount "$target" --bind "$src"
    if [[ $mode == ro ]]; then
        mount -o remount,bind,ro "$target" || die "could not make $target read-only"
        [[ $(findmnt -n -o VFS-OPTIONS --mountpoint "$target" | tail -n1) == ro* ]] ||
            die "$target is not read-only after remount"
    fi
}

mount_system() {   # /proc, /sys, /dev and DNS for a chroot at $1
    local root=$1 t
    t=$(chroot_path "$root" /proc)
    mkdir -p -- "$t"
    if mount -t proc proc "$t" 2>/dev/null; then MOUNTS+=("$t"); else bind_mount ro /proc "$root" /proc; fi
    bind_mount ro /sys "$root" /sys
    bind_mount rw /dev "$root" /dev
    bind_mount ro /etc/resolv.conf "$root" /etc/resolv.conf
    # Trust what the host trusts (e.g. a TLS-intercepting proxy's CA) without
    # touching the chroot's own certificate store.
    if [[ -n $HOST_CA ]]; then bind_mount ro "$HOST_CA" "$root" "$IN_HOST_CA"; fi
}

# Unmounts everything (used between the apt phase and the rename).
unmount_now() {
    unmount_all || die "could not unmount everything below the chroot"
}

# --------------------------------------------------------------- the chroot --
# A clean environment for system commands in a chroot: chroot ROOT "${ROOT_ENV[@]}" CMD...
ROOT_ENV=(/usr/bin/env -i HOME=/root LANG=C.UTF-8 "TERM=${TERM:-dumb}" DEBIAN_FRONTEND=noninteractive
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin)

chroot_healthy() {
    local root=$1 status
    [[ -f $root/$STAMP_NAME ]] || { say "no completion stamp in $root"; return 1; }
    if ! grep -qx "format=$STAMP_FORMAT" "$root/$STAMP_NAME" ||
        ! grep -qx "packages=${PACKAGES[*]}" "$root/$STAMP_NAME"; then
        say "the chroot was built with different settings"
        return 1
    fi
    [[ -x $root/bin/sh && -x $root/usr/bin/env && -f $root/usr/include/embree4/rtcore.h ]] ||
        { say "files missing in the chroot"; return 1; }
    # shellcheck disable=SC2016 # a dpkg-query format
    status=$(chroot "$root" "${ROOT_ENV[@]}" dpkg-query -W -f='${db:Status-Abbrev}\n' "${PACKAGES[@]}" 2>/dev/null) ||
        { say "dpkg-query failed in the chroot"; return 1; }
    if grep -qv '^ii' <<<"$status"; then say "packages not fully installed in the chroot"; return 1; fi
    return 0
}

create_chroot() {
    local mirror
    mirror=$(detect_mirror)
    valid_path "/${mirror#*://}" || die "mirror URL $mirror looks odd"
    safe_rm_tree "$TMP_DIR"
    mkdir -p -- "$TMP_DIR"
    : >"$TMP_DIR/$MARKER_NAME"

    phase_begin debootstrap
    say "debootstrap --variant=minbase $SUITE $TMP_DIR $mirror"
    run_bg debootstrap --variant=minbase --components=main \
        --keyring=/usr/share/keyrings/debian-archive-keyring.gpg \
        "$SUITE" "$TMP_DIR" "$mirror" || die "debootstrap $SUITE from $mirror failed"
    unmount_now   # debootstrap unmounts its own /proc and /sys, but make sure
    phase_end

    phase_begin apt
    # No daemons may start from package scripts inside the chroot.
    printf '#!/bin/sh\nexit 101\n' >"$TMP_DIR/usr/sbin/policy-rc.d"
    chmod 755 "$TMP_DIR/usr/sbin/policy-rc.d"
    mount_system "$TMP_DIR"
    local apt_opts=(-q)
    [[ -n $HOST_CA ]] && apt_opts+=(-o "Acquire::https::CAInfo=$IN_HOST_CA")
    # shellcheck disable=SC2016 # expanded by the inner sh
    run_bg chroot "$TMP_DIR" "${ROOT_ENV[@]}" sh -ec '
        n=$1; shift
        apt-get "$@" update
        apt-get "$@" -y --no-install-recommends install $n
        apt-get "$@" clean
        rm -rf /var/lib/apt/lists/*' sh "${PACKAGES[*]}" "${apt_opts[@]}" || die "apt-get install ${PACKAGES[*]} failed in the chroot"
    unmount_now
    local embree
    embree=$(awk '/#define RTC_VERSION_STRING/ { gsub(/"/, "", $3); print $3 }' \
        "$TMP_DIR/usr/include/embree4/rtcore_config.h" 2>/dev/null) || true
    [[ -n $embree ]] || die "the chroot has no embree4/rtcore_config.h after installing libembree-dev"
    mkdir -p -- "$TMP_DIR$IN_CARGO_HOME" "$TMP_DIR$IN_TARGET"
    {
        echo "format=$STAMP_FORMAT"
        echo "packages=${PACKAGES[*]}"
        echo "suite=$SUITE"
        echo "mirror=$mirror"
        echo "embree=$embree"
        echo "created=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
    } >"$TMP_DIR/$STAMP_NAME.new"
    mv -- "$TMP_DIR/$STAMP_NAME.new" "$TMP_DIR/$STAMP_NAME"
    [[ -z $(mounts_below "$TMP_DIR") ]] || die "internal: mounts below $TMP_DIR before rename"
    mv -T -- "$TMP_DIR" "$DIR"
    phase_end
    say "chroot ready: $DIR ($(du -sh --one-file-system "$DIR" | cut -f1), Embree $embree)"
}

phase_begin chroot
if [[ -d $DIR ]] && chroot_healthy "$DIR"; then
    CHROOT_STATE="cached chroot, created $(sed -n 's/^created=//p' "$DIR/$STAMP_NAME")"
    phase_end
else
    if [[ -e $DIR ]]; then
        say "the cached chroot $DIR is incomplete or stale; rebuilding it"
        safe_rm_tree "$DIR"
    fi
    phase_end
    CHROOT_STATE="fresh chroot"
    create_chroot
fi
# shellcheck disable=SC2016 # a dpkg-query format
EMBREE_PKG=$(chroot "$DIR" "${ROOT_ENV[@]}" dpkg-query -W -f='${Version}' libembree-dev)
say "chroot: Debian $(cat "$DIR/etc/debian_version"), libembree-dev $EMBREE_PKG"

# ------------------------------------------------------------------ mounts --
phase_begin mount
mount_system "$DIR"
bind_mount ro "$SYSROOT" "$DIR" "$IN_TOOLCHAIN"
bind_mount ro "$REPO" "$DIR" "$REPO"
ASSETS_IN=
if [[ -d $ASSETS ]]; then
    inside "$ASSETS" "$REPO" || bind_mount ro "$ASSETS" "$DIR" "$ASSETS"
    ASSETS_IN=$ASSETS
fi
for f in config.toml config; do   # host cargo settings (not credentials), if any
    if [[ -f $HOST_CARGO_HOME/$f ]]; then bind_mount ro "$HOST_CARGO_HOME/$f" "$DIR" "$IN_CARGO_HOME/$f"; fi
done
mkdir -p -- "$DIR$IN_CARGO_HOME" "$DIR$IN_TARGET"
phase_end

# Environment inside the chroot: clean, plus a whitelist of what matters to cargo.
BUILD_ENV=(
    HOME=/root USER=root LOGNAME=root LANG=C.UTF-8 TERM="${TERM:-dumb}"
    PATH="$IN_TOOLCHAIN/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
    RUSTC="$IN_TOOLCHAIN/bin/rustc" RUSTDOC="$IN_TOOLCHAIN/bin/rustdoc"
    CARGO_HOME="$IN_CARGO_HOME" CARGO_TARGET_DIR="$IN_TARGET"
)
[[ -n $ASSETS_IN ]] && BUILD_ENV+=(SNELL_ASSETS="$ASSETS_IN")
[[ -n $HOST_CA ]] && BUILD_ENV+=(CARGO_HTTP_CAINFO="$IN_HOST_CA" SSL_CERT_FILE="$IN_HOST_CA")
while IFS= read -r name; do
    case $name in
        SNELL_CHROOT | SNELL_ASSETS | SNELL_MIRROR | SNELL_NO_UNSHARE | SNELL_EMBREE4_IN_NS | SNELL_ALLOW_NO_TESTS | SNELL_LOCK_TIMEOUT) ;;
        CARGO_HTTP_CAINFO) ;;   # a host path; replaced by the mounted host CA bundle
        CI | RUST_BACKTRACE | RUST_LIB_BACKTRACE | RUST_LOG | RUST_TEST_* | RUST_MIN_STACK | RUSTFLAGS | SNELL_* | \
            CARGO_TERM_* | CARGO_BUILD_JOBS | CARGO_NET_* | CARGO_HTTP_* | CARGO_PROFILE_* | CARGO_INCREMENTAL | \
            http_proxy | https_proxy | HTTP_PROXY | HTTPS_PROXY | no_proxy | NO_PROXY | all_proxy | ALL_PROXY)
            BUILD_ENV+=("$name=${!name}") ;;
    esac
done < <(compgen -e)

# Runs CMD... in the chroot, in the repository: run_bg "${IN_BUILD[@]}" CMD...
IN_BUILD=(chroot "$DIR" /usr/bin/env -i -C "$REPO" "${BUILD_ENV[@]}")

LOG_DIR=$(mktemp -d /tmp/embree4-check.XXXXXX)

# ----------------------------------------------------------------- checks --
phase_begin build
run_bg "${IN_BUILD[@]}" cargo --version || die "cargo does not run inside the chroot"
run_bg "${IN_BUILD[@]}" cargo build --release || die "cargo build --release failed against Embree $EMBREE_PKG"
phase_end

# First prove which Embree the build linked, so that this is known even if tests fail.
phase_begin info
run_bg --log "$LOG_DIR/info.log" "${IN_BUILD[@]}" cargo run --release -- info ||
    die "cargo run --release -- info failed"
INFO_LINE=$(grep -m1 -E 'Embree 4\.[0-9]' "$LOG_DIR/info.log") ||
    die "'snell info' does not report Embree 4.x (got: $(grep -m1 -i embree "$LOG_DIR/info.log" || echo 'no Embree line'))"
BIN_PATH=$(chroot_path "$DIR" "$IN_TARGET/release/snell")
if [[ -x $BIN_PATH ]]; then
    LDD=$(chroot "$DIR" "${ROOT_ENV[@]}" ldd "$IN_TARGET/release/snell") || die "ldd $IN_TARGET/release/snell failed"
    [[ $LDD == *libembree4.so* ]] || die "$IN_TARGET/release/snell (in the chroot) is not linked against libembree4.so"
fi
phase_end

phase_begin test-build
NO_RUN_ARGS=()
for a in "${CARGO_ARGS[@]}"; do
    [[ $a == -- ]] && break   # test-harness arguments do not apply to --no-run
    NO_RUN_ARGS+=("$a")
done
run_bg "${IN_BUILD[@]}" cargo test --release --test tests --no-run "${NO_RUN_ARGS[@]}" ||
    die "cargo test --release --test tests --no-run ${NO_RUN_ARGS[*]} failed to build"
phase_end

phase_begin tests
TEST_RC=0
run_bg --log "$LOG_DIR/tests.log" "${IN_BUILD[@]}" cargo test --release --test tests "${CARGO_ARGS[@]}" || TEST_RC=$?
read -r PASSED FAILED < <(awk '/^test result:/ {
        for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
    } END { print p + 0, f + 0 }' "$LOG_DIR/tests.log")
if ((TEST_RC != 0)); then
    if ((PASSED + FAILED == 0)); then RESULT="no test results: it did not build or run"; else RESULT="$FAILED failed, $PASSED passed"; fi
    die "cargo test --release --test tests ${CARGO_ARGS[*]} failed against Embree $EMBREE_PKG ($RESULT)"
fi
if ((PASSED == 0)) && [[ -z ${SNELL_ALLOW_NO_TESTS:-} ]]; then
    die "no test passed ($FAILED failed) with filter '${CARGO_ARGS[*]}' (set SNELL_ALLOW_NO_TESTS=1 to accept)"
fi
phase_end

SUCCESS_LINE="OK: $PASSED test(s) passed against Embree 4 (libembree-dev $EMBREE_PKG, Debian $SUITE); info: $INFO_LINE"
exit 0
