# SLURM profile for snakemake-executor-plugin-slurm (a dependency of fibrenet).
#   snakemake --workflow-profile profiles/slurm                              # full matrix
#   snakemake --workflow-profile profiles/slurm --configfile config/smoke.yaml
# Give it as the *workflow* profile: Snakemake 9 always adds a workflow
# profile, profiles/default unless --workflow-profile names another one, and
# the workflow profile's keys override those of any --profile. Run from the
# repository root on a login node (inside tmux/screen: the main snakemake
# process submits and watches the jobs).
#
# Threads and resources (runtime in minutes, mem_mb) come from the workflow
# config (config/config.yaml `threads:` and `resources:`, smaller in
# config/smoke.yaml); this profile sets none, so that what the config asks for
# is what SLURM gets. Jobs go to the cluster's default partition; if your site
# needs a partition or an account, add them here:
#   default-resources:
#     slurm_partition: "<partition>"
#     slurm_account: "<account>"
# .ci/slurm_test.sh runs the smoke workflow through this file on a one-node
# cluster on localhost and compares the results with a local run.
executor: slurm
jobs: 100
printshellcmds: true
keep-going: true
rerun-incomplete: true
show-failed-logs: true
latency-wait: 60
retries: 1
