# Priors of the learned duration model (heron.learning), log scale:
#   log(actual / physics estimate) = kind factor[kind] + verb factor[kind, verb]
#                                    + agent factor[agent] + noise
# The physics model's stated uncertainty per verb and agent kind is a factor of
# e^0.6 = 1.8 either way (one standard deviation): its hand times and arm kinematics are
# textbook figures, not measurements of this person or robot. That 0.6 is split in two
# (0.45^2 + 0.4^2 = 0.6^2): kind_sd, the part a kind's manipulation verbs share (one
#   arm speed, one set of hand times: if they are off, they are off for pick, put and
#   open alike), and verb_sd, the part each verb has on its own.
# no_kind_factor: verbs whose time is not built from those figures: cooking (recipe
#   tables; a tighter verb prior, verb_sd_by_verb) and slicing (the paper's stated 25 s
#   of cutting): no kind factor. (Measured on 12 bench trials, 3 per task, 1h1r: MAPE
#   after two tasks per agent 23.1 % without kind factors, 14.5 % with one on every
#   non-cooking verb, 12.0 % as here.)
# agent_sd: how much one agent differs from others of its kind (the human model's
#   kappa spread sigma / mu = 0.1; two robots of one model are alike).
# noise_sd: spread of a single observation around the model (a report, a sensor).
# drift_sd: how much an agent's factor may move between sessions (a person's speed
#   varies day to day); added to the stored posterior when it becomes the next prior.
kind_sd:
  human: 0.45
  robot: 0.45
verb_sd:
  human: 0.4
  robot: 0.4
verb_sd_by_verb:
  heat: 0.2
  boil: 0.2
no_kind_factor: [heat, boil, slice]
agent_sd:
  human: 0.1
  robot: 0.05
noise_sd: 0.1
drift_sd:
  verb: 0.0
  human: 0.1
  robot: 0.02
# slope: per kind, how much the actual time follows the estimate beyond the factors:
#   log(actual / estimate) gains slope[kind] * log(estimate / slope_pivot[kind]) on its
#   manipulation verbs (those with a kind factor). 0 = proportional to the estimate;
#   -1 = the same whatever the estimate (e.g. a carry the estimate counts that the real
#   task does not take). slope_pivot: a typical manipulation estimate of the kind, s.
# slope_sd 1.0: the physics model states no uncertainty on how a time scales with its
#   estimate (mostly the carry), so the prior keeps both natural answers within one
#   standard deviation, 0 (proportional) and -1 (flat); 0.3 put -1 at 3.3 sd, so the
#   first observations of short and long estimates could hardly move it (issue 18,
#   docs/bench_issue18.md, session 11).
slope_sd:
  human: 1.0
  robot: 1.0
slope_pivot:
  human: 5.0
  robot: 8.0
# slope_mean: the prior's mean of the slope. 0: the physics model's own claim, a time
#   proportional to its estimate. -0.5 (an estimate e planned as sqrt(e x pivot) at t = 0)
#   lowered every method's t = 0 MAPE from 47-58 % to 30-36 %, but LLaMAR-like gained as
#   much as HERON from it on held-out seeds, more on chicken 1h1r and baking 2h2r (-0.25
#   too on baking 2h2r; issue 18, docs/bench_issue18.md, session 12).
slope_mean:
  human: 0.0
  robot: 0.0
