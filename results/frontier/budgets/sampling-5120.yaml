# Written by results/frontier/run_budgets.sh.
/**:
  ros__parameters:
    strategy: "sampling"
    sampling_width: 5120
