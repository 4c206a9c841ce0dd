# A cup of coffee (the example of the paper's decomposition prompt).
dish: coffee
names: [coffee, espresso]
groups: {}
shared:
  - {key: mug, do: pickup_Mug, always: true}
  - {key: place, do: put_Mug_in_CoffeeMachine, after: [mug]}
  - {key: on, do: toggle_on_CoffeeMachine, after: [place]}
  - {key: off, do: toggle_off_CoffeeMachine, after: [on]}
goal:
  always: ["Mug in CoffeeMachine"]
