# Snakemake profile for a SLURM cluster (one job per rule instance; docs/pipeline.md, "On a SLURM cluster"):
#
#   .venv/bin/snakemake --profile workflow/profiles/slurm
#
# The executor plugin (snakemake-executor-plugin-slurm) is in requirements.txt.
# Every rule declares mem_mb and runtime (minutes; workflow/rules/common.smk, resources_of) and
# runs on one thread; SLURM gets them as --mem, --time and --cpus-per-task. Set your partition and account below (or
# with --default-resources on the command line). The venv of tools/setup.sh
# must be on a file system the compute nodes share; jobs run its `python`.
# Tested on a one-node cluster (tools/slurm-local.sh, tests/pipeline/test_slurm.py).
executor: slurm
jobs: 50                  # scenarios in flight at once
latency-wait: 60          # shared file systems can be slow to show a finished file
retries: 1                # a node failure reruns the job once; a bad scenario fails twice
keep-going: true          # one failed scenario does not stop the others
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "compute"   # edit: your partition
  slurm_account: ""            # edit: your account, if your site needs one
  mem_mb: 4000
  runtime: 60
