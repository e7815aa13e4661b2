#!/usr/bin/env bash
# A one-node Slurm on this machine, for the `reyes submit` tests and for people trying it.
#
#   tools/slurm-local.sh start    install slurm-wlm and munge with apt when missing (needs root,
#                                 Debian), write a one-node slurm.conf for this machine, start
#                                 munged, slurmctld and slurmd, and wait until the node is idle
#   tools/slurm-local.sh status   wait (up to 60 s) until `sinfo` shows the node idle; exit 1 if
#                                 it does not
#   tools/slurm-local.sh stop     stop the daemons this script started (by the pids it recorded)
#
# State, spool, logs and pid files live under $REYES_SLURM_DIR (default /var/tmp/reyes-slurm).
# The configuration is written to /etc/slurm/slurm.conf, where sbatch, sinfo and sacct look
# for it, unless a slurm.conf this script did not write is there already (a real cluster's):
# then it refuses and changes nothing. There is no accounting database: `sacct` is not usable,
# and `reyes submit --wait` reads its per-task logs instead.
#
# `start` on a Slurm that already answers does nothing and exits 0; it prints "already running"
# so callers (.ci/run) know not to stop what they did not start.
set -euo pipefail

dir=${REYES_SLURM_DIR:-/var/tmp/reyes-slurm}
conf=/etc/slurm/slurm.conf
marker="# written by reyes tools/slurm-local.sh"
munge_socket_dir=/run/munge

say() { echo "slurm-local: $*" >&2; }

need_root() {
    if [ "$(id -u)" -ne 0 ]; then
        say "needs root (it installs packages, writes $conf and starts daemons)"
        exit 1
    fi
}

install_packages() {
    if command -v sbatch >/dev/null && command -v slurmctld >/dev/null \
        && command -v slurmd >/dev/null && command -v munged >/dev/null; then
        return
    fi
    if ! command -v apt-get >/dev/null; then
        say "sbatch, slurmctld, slurmd or munged missing and no apt-get: install Slurm (Debian: slurm-wlm, munge)"
        exit 1
    fi
    say "installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null
}

# Whether the controller answers and the node is idle.
node_idle() {
    sinfo --noheader --format=%t 2>/dev/null | grep -qx 'idle'
}

controller_answers() {
    timeout 5 sinfo --noheader >/dev/null 2>&1
}

# Alive pid recorded in FILE, or nothing.
recorded_pid() {
    local file=$1 pid
    [ -s "$file" ] || return 1
    pid=$(cat "$file")
    kill -0 "$pid" 2>/dev/null && echo "$pid"
}

write_conf() {
    if [ -e "$conf" ] && ! grep -qF "$marker" "$conf"; then
        say "$conf exists and was not written by this script (a real cluster's?): not touching it"
        exit 1
    fi
    local host cpus memory node_line
    host=$(hostname -s)
    # slurmd -C prints this machine's node line (CPUs, sockets, cores, threads, memory).
    node_line=$(slurmd -C | head -1)
    cpus=$(nproc)
    memory=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node_line")
    # Leave 5% of the memory to the system, as a node's RealMemory usually does.
    memory=$((memory * 95 / 100))
    mkdir -p "$dir/state" "$dir/spool" "$dir/log" /etc/slurm
    cat >"$conf" <<EOF
$marker; state under $dir
ClusterName=reyes-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
DefMemPerCPU=$((memory / cpus))
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MaxArraySize=100001
MaxJobCount=100000
MinJobAge=300
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
        return
    fi
    if [ ! -s /etc/munge/munge.key ]; then
        say "creating a munge key"
        mungekey --create --keyfile=/etc/munge/munge.key 2>/dev/null \
            || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
        chown munge:munge /etc/munge/munge.key
        chmod 0400 /etc/munge/munge.key
    fi
    mkdir -p "$munge_socket_dir" /var/log/munge /var/lib/munge
    chown munge:munge "$munge_socket_dir" /var/log/munge /var/lib/munge
    runuser -u munge -- /usr/sbin/munged --pid-file="$munge_socket_dir/munged.pid"
    echo started >"$dir/munged.ours"
}

start_daemons() {
    if ! recorded_pid "$dir/slurmctld.pid" >/dev/null; then
        # -c: a fresh queue, without jobs left from an earlier run.
        /usr/sbin/slurmctld -c -f "$conf"
    fi
    if ! recorded_pid "$dir/slurmd.pid" >/dev/null; then
        /usr/sbin/slurmd -f "$conf"
    fi
}

wait_idle() {
    local i
    for i in $(seq 1 60); do
        if node_idle; then
            say "node $(hostname -s) idle ($(nproc) CPUs)"
            return 0
        fi
        sleep 1
    done
    say "the node did not become idle within 60 s; sinfo says:"
    sinfo >&2 || true
    say "logs: $dir/log/"
    return 1
}

stop_pidfile() {
    local name=$1 file=$2 pid i
    if pid=$(recorded_pid "$file"); then
        kill "$pid"
        for i in $(seq 1 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
        say "stopped $name ($pid)"
    fi
    rm -f "$file"
}

case "${1:-}" in
start)
    if command -v sinfo >/dev/null && [ -e "$conf" ] && controller_answers; then
        say "already running"
        wait_idle
        exit
    fi
    need_root
    install_packages
    mkdir -p "$dir"
    write_conf
    start_munge
    start_daemons
    wait_idle
    ;;
status)
    wait_idle
    ;;
stop)
    stop_pidfile slurmd "$dir/slurmd.pid"
    stop_pidfile slurmctld "$dir/slurmctld.pid"
    if [ -e "$dir/munged.ours" ]; then
        stop_pidfile munged "$munge_socket_dir/munged.pid"
        rm -f "$dir/munged.ours"
    fi
    ;;
*)
    echo "usage: $0 start|status|stop" >&2
    exit 2
    ;;
esac
