#!/bin/bash
# A single-node Slurm on this machine (Debian's packages), for tests/render/test_slurm.py. Run as root.
#   bash tests/slurm_single_node.sh        install and start munged, slurmctld, slurmd (those not running)
#   bash tests/slurm_single_node.sh stop   stop the ones the start above started, nothing else
set -euo pipefail
started=/run/terravolve-slurm.started
if [ "${1:-}" = stop ]; then
  [ -f "$started" ] || exit 0
  while read -r daemon; do
    pkill -x "$daemon" 2>/dev/null || true
    for _ in $(seq 50); do pgrep -x "$daemon" >/dev/null || break; sleep 0.1; done
  done < <(tac "$started")
  rm -f "$started"
  exit 0
fi
install() { DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null; }
install || { apt-get update -qq && install; }
host=$(hostname -s)
mkdir -p /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
chown munge:munge /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=terravolve
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
# each daemon that is not running yet is started, and written down for `stop`
start() { pgrep -x "$1" >/dev/null && return 0; shift_name=$1; shift; "$@"; echo "$shift_name" >> "$started"; }
start munged runuser -u munge -- /usr/sbin/munged
start slurmctld /usr/sbin/slurmctld
start slurmd /usr/sbin/slurmd
sleep 3
sinfo
