# How the physics estimator turns a sub-task into motion. Every number here is a
# default that users can override by editing a copy and passing it to the estimator.
#
# A verb is a sequence of phases at the places its grounding phi(task) names:
#   at: obj     - the task's object where it lies now (its original place, unless fetched)
#   at: start   - the task's start location; at: end - its end location
#   carry       - move from the start location to the end location (navigation)
#   cook        - wait for the physical process (cooking_times.yaml; an appliance
#                 switched on with nothing timed to process takes no time)
verbs:
  pickup:     [{phase: grasp, at: start}, {phase: carry}, {phase: release, at: end}]
  put_in:     [{phase: grasp, at: start}, {phase: carry}, {phase: release, at: end}]
  put_on:     [{phase: grasp, at: start}, {phase: carry}, {phase: release, at: end}]
  open:       [{phase: operate, at: start}]
  close:      [{phase: operate, at: start}]
  toggle_on:  [{phase: press, at: start}, {phase: cook}]
  toggle_off: [{phase: press, at: start}]
  slice:      [{phase: cut, at: start}]
  heat:       [{phase: press, at: start}, {phase: cook}, {phase: press, at: start}]
  boil:       [{phase: press, at: start}, {phase: cook}, {phase: press, at: start}]

# Robot arm phases (paper Appendix E): manipulation overhead, end-effector travel
# (approach + retreat) at the arm's average speed, fine-tuning, gripper actuations,
# plus any fixed process time (a door swing, the strokes of a cut).
robot_phases:
  grasp:   {overhead: true,  fine_tuning: true, gripper_open: 1, gripper_close: 1, process: 0.0}
  release: {overhead: false, fine_tuning: true, gripper_open: 1, gripper_close: 0, process: 0.0}
  operate: {overhead: true,  fine_tuning: true, gripper_open: 1, gripper_close: 1, process: 1.5}
  press:   {overhead: true,  fine_tuning: true, gripper_open: 0, gripper_close: 0, process: 0.3}
  cut:     {overhead: true,  fine_tuning: true, gripper_open: 1, gripper_close: 1, process: 20.0}

# A person's hand time per phase, seconds (slicing: the paper's 25 s estimate).
human_phases:
  grasp: 1.5
  release: 1.0
  operate: 2.0
  press: 1.0
  cut: 25.0

# The arm pre-shapes at a ready pose `ready_offset` metres ahead of its mount at the
# object's height, then approaches the remaining horizontal distance and retreats
# the same way; an approach is never shorter than `min_arm_travel` metres.
ready_offset: 0.3
min_arm_travel: 0.2

# Large fixtures are worked at their nearest edge, not at their centre: no reach check,
# and the arm travels at most `fixture_arm_travel` metres horizontally to them.
large_fixtures: [CounterTop, DiningTable, Fridge, Cabinet, Drawer, Sink, SinkBasin, Shelf,
                 ShelvingUnit, Floor, GarbageCan, SideTable, CoffeeTable, Desk, Stool, Chair]
fixture_arm_travel: 0.4

# Receptacles that stay where they are (put into them at their place); anything
# pickupable that the graph fetches is used at the work area instead.
work_area_type: CounterTop
