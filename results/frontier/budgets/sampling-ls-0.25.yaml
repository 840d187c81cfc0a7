# Written by results/frontier/run_budgets.sh.
/**:
  ros__parameters:
    strategy: "sampling-ls"
    ls_time_limit_s: 0.25
    ls_max_stall: 100000000
