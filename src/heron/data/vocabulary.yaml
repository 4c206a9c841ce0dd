# Words people use for AI2-THOR object types (lower case). Plurals ending in -s/-es
# are folded automatically; list irregular ones here. Types not in any AI2-THOR
# kitchen (Chicken, Pasta, Flour, Sugar) are benchmark proxies (see benchmarks).
words:
  salt: SaltShaker
  salt shaker: SaltShaker
  pepper: PepperShaker
  pepper shaker: PepperShaker
  coffee machine: CoffeeMachine
  stove: StoveBurner
  burner: StoveBurner
  counter: CounterTop
  countertop: CounterTop
  fridge: Fridge
  refrigerator: Fridge
  microwave: Microwave
  potatoes: Potato
  tomatoes: Tomato
  cucumber: Cucumber
  carrot: Carrot
  onion: Onion
  chicken: Chicken
  pasta: Pasta
  spaghetti: Pasta
  flour: Flour
  sugar: Sugar
  egg: Egg
  eggs: Egg
  lettuce: Lettuce
  apple: Apple
  tomato: Tomato
  potato: Potato
  bread: Bread
# Words that never name an ingredient (adjectives, fillers).
ignore: [grilled, sliced, fresh, some, a, an, the, please, also, and, more, extra, little, bit, of, only,
         make, cook, prepare, bake, want, like, would, can, could, you, me, help, i, id, to, for, my,
         with, without, not, no, add, plus, instead, but, just, some]
# Receptacles whose door is shut again after things are taken out of them.
close_after_use: [Fridge, Microwave]
