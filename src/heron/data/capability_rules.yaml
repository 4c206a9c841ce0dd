# Who may do what, beyond physics (reach). The first matching rule decides; a task
# that no rule forbids is allowed. These encode the failures the paper's analysis
# (Appendix J) calls out: knife work and stove/cooking judgement stay with people.
- verbs: [slice]
  kinds: [robot]
  allowed: false
  reason: "knife work needs human dexterity and is unsafe for the robot (sharp tool)"
- verbs: [heat, boil]
  kinds: [robot]
  allowed: false
  reason: "cooking on heat needs human judgement (doneness, fire safety)"
- verbs: [toggle_on, toggle_off]
  objects: [StoveBurner, StoveKnob]
  kinds: [robot]
  allowed: false
  reason: "turning a stove burner on or off is kept with the human (fire safety)"
