#!/bin/bash
# The driver of a Slurm study as a job of its own: `sbatch studies/command/driver.sbatch` from
# the clone's folder.  It is light (one core: it fits the surfaces and submits one job array per
# iteration) but lives as long as the study, so it asks for the study's whole wall time; the
# cluster must let jobs submit jobs.  Ten minutes before its wall time Slurm sends SIGTERM:
# neckopt stops submitting, cancels the unfinished runs of its array, records every finished run
# and exits 143; the same sbatch command again continues it (--resume reuses the finished runs
# and runs the cancelled ones again).
#SBATCH --job-name=neckopt-driver
#SBATCH --time=2-00:00:00
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --signal=B:TERM@600
#SBATCH --output=neckopt-driver-%j.out
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"
# exec: neckopt itself receives the SIGTERM (a shell waiting on it would not pass it on)
exec .venv/bin/neckopt run studies/command/lsdyna-like-slurm.yaml --resume
