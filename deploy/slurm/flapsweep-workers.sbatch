#!/bin/bash
# Pilot workers on a Slurm cluster: an array of allocations, each one worker process that solves
# as many points at once as it has cores, and leaves when the queue has been empty for five
# minutes. Many points share one allocation, as HPC centres ask, rather than a job per point.
#
#   FLAPSWEEP_DATABASE=postgres://flapsweep:…@db.cluster/flapsweep sbatch --array=0-15 deploy/slurm/flapsweep-workers.sbatch
#
# The database must be reachable from the compute nodes; the API (flapsweep serve --workers 0)
# runs elsewhere, on a login or service node, and has migrated the schema.
#SBATCH --job-name=flapsweep-worker
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=16
#SBATCH --time=04:00:00
#SBATCH --signal=TERM@120
set -euo pipefail
: "${FLAPSWEEP_DATABASE:?set FLAPSWEEP_DATABASE to the PostgreSQL URL}"
# Slurm sends SIGTERM two minutes before the time limit (--signal): the worker drains, its
# running points finish or go back to the queue.
exec flapsweep worker --concurrency "${SLURM_CPUS_PER_TASK:-1}" --exit-when-idle 300 --shutdown-grace-s 90
