# Written by results/frontier/run_budgets.sh.
/**:
  ros__parameters:
    strategy: "reconstruct"
    rc_replans: 150
    rc_max_stall: 1000000
