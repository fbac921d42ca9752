#!/usr/bin/env bash
# Start a one-node Slurm cluster on this machine (Debian's slurm-wlm with munge), for the test of
# `cargo xtask ablate --emit slurm` (xtask/tests/slurm.rs). Idempotent: installs what is missing, writes
# /etc/slurm/slurm.conf only when absent (or when it is ours), starts only the daemons that are not running, and
# returns once `sinfo` shows the node idle. Needs root and Debian's package registry. See
# shared/slurm-one-node.md for the setup this follows.
#
#   bash xtask/tests/start-slurm.sh          # install if missing, start, wait until idle
#   bash xtask/tests/start-slurm.sh --stop   # stop the daemons this script started (by their PIDs)
set -euo pipefail

STATE=/run/cairn-slurm
MARKER="# Written by cairn xtask/tests/start-slurm.sh"

log() { echo "start-slurm: $*" >&2; }

stop() {
    for name in slurmd slurmctld munged; do
        pidfile="$STATE/$name.pid"
        if [[ -f $pidfile ]]; then
            pid=$(cat "$pidfile")
            if kill -0 "$pid" 2>/dev/null; then
                log "stopping $name (pid $pid)"
                kill "$pid" || true
                for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            fi
            rm -f "$pidfile"
        fi
    done
    rm -f /run/slurmctld.pid /run/slurmd.pid
}

if [[ ${1:-} == --stop ]]; then
    stop
    exit 0
fi

node_state() { timeout 5 sinfo -h -o %T 2>/dev/null | head -n1 || true; }

if command -v sinfo >/dev/null 2>&1; then
    case "$(node_state)" in
        idle* | mixed* | allocated* | completing*)
            log "Slurm already running ($(node_state))"
            exit 0
            ;;
    esac
fi

if [[ $(id -u) -ne 0 ]]; then
    log "must run as root to install and start Slurm"
    exit 1
fi

# 1. Install.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
    || ! command -v munged >/dev/null; then
    log "installing slurmctld slurmd slurm-client munge"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurmctld slurmd slurm-client munge >/dev/null
fi

mkdir -p "$STATE"

# 2. Munge: key, directories, daemon.
if [[ ! -f /etc/munge/munge.key ]]; then
    log "creating the munge key"
    mungekey --create
fi
for dir in /etc/munge /run/munge /var/log/munge /var/lib/munge; do
    mkdir -p "$dir"
    chown munge:munge "$dir"
done
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    log "starting munged"
    runuser -u munge -- munged
    for _ in $(seq 50); do
        pgrep -u munge -x munged >"$STATE/munged.pid" 2>/dev/null && break
        sleep 0.1
    done
    munge -n | unmunge >/dev/null
fi

# 3. slurm.conf, from this machine's hardware (`slurmd -C`, without RealMemory).
NODE=$(hostname -s)
CONF=/etc/slurm/slurm.conf
if [[ ! -f $CONF ]] || grep -qF "$MARKER" "$CONF"; then
    hw=$(slurmd -C | head -n1 | tr ' ' '\n' | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore)=' \
        | tr '\n' ' ')
    mkdir -p /etc/slurm
    cat >"$CONF" <<EOF
$MARKER
ClusterName=cairn
SlurmctldHost=$NODE
SlurmUser=slurm
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$NODE ${hw}State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
    log "wrote $CONF"
else
    log "keeping the existing $CONF (not written by this script)"
fi

# 4. Directories and daemons.
mkdir -p /var/spool/slurmctld /var/log/slurm /var/spool/slurmd
chown slurm:slurm /var/spool/slurmctld /var/log/slurm

running() { [[ -f "$STATE/$1.pid" ]] && kill -0 "$(cat "$STATE/$1.pid")" 2>/dev/null; }

if ! running slurmctld; then
    rm -f /run/slurmctld.pid
    log "starting slurmctld"
    setsid slurmctld -D >/var/log/slurm/slurmctld.out 2>&1 </dev/null &
    echo $! >"$STATE/slurmctld.pid"
fi
if ! running slurmd; then
    rm -f /run/slurmd.pid
    log "starting slurmd"
    setsid slurmd -D >/var/log/slurm/slurmd.out 2>&1 </dev/null &
    echo $! >"$STATE/slurmd.pid"
fi

# 5. Wait for the node.
for _ in $(seq 300); do
    case "$(node_state)" in
        idle* | mixed* | allocated*)
            log "Slurm is up: node $NODE $(node_state)"
            exit 0
            ;;
    esac
    sleep 0.1
done
log "Slurm did not come up within 30 s; last state '$(node_state)'; logs under /var/log/slurm:"
tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
exit 1
