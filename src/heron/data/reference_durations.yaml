# Ground-truth durations of primitive sub-tasks, seconds: the averages of the paper's
# Table 3 (BRS, TeleMoMa, AIrOA MoMa mobile-manipulation datasets). Other verbs use
# the physics estimate. Simulated trials run on these; planners never see them.
pickup: 9.16
put_on: 10.07
put_in: 5.97
open: 5.31
close: 3.76
