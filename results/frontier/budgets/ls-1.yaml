# Written by results/frontier/run_budgets.sh.
/**:
  ros__parameters:
    strategy: "ls"
    ls_time_limit_s: 1
    ls_max_stall: 100000000
