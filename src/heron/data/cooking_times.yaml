# Physical process time of Heat_<Obj>_by_<Rec> and Boil_<Obj>_by_<Rec>, and of the
# process an appliance runs once switched on (toggle_on_<Appliance>: toasting, brewing),
# seconds. The first row whose verb matches and whose object and receptacle match (or
# are "*") wins; a row with `contains` applies only when that ingredient was put in the
# object beforehand. An appliance with no toggle_on row runs no timed process.
# Values follow the paper's logs (Appendix G) where it gives them.
- {verb: heat, object: Mug, by: Microwave, seconds: 60, note: "a mug in the microwave (the paper's Task 2 mug cake)"}
- {verb: heat, object: Pot, by: StoveBurner, contains: Chicken, seconds: 900, note: "chicken stewed in a pot (paper Task 3)"}
- {verb: heat, object: Pot, by: StoveBurner, contains: Egg, seconds: 540, note: "hard-boiled egg"}
- {verb: heat, object: Pot, by: StoveBurner, seconds: 120, note: "bringing the pot's water to the boil"}
- {verb: heat, object: Pan, by: StoveBurner, contains: Egg, seconds: 180, note: "frying an egg"}
- {verb: heat, object: Pan, by: StoveBurner, seconds: 600, note: "grilling vegetables in a pan (paper Task 3)"}
- {verb: boil, object: Pasta, by: Pot, seconds: 600, note: "boiling pasta (paper Task 4)"}
- {verb: boil, object: Egg, by: Pot, seconds: 540, note: "hard-boiled egg"}
- {verb: toggle_on, object: Toaster, by: "*", contains: Bread, seconds: 120, note: "toasting bread"}
- {verb: toggle_on, object: CoffeeMachine, by: "*", contains: Mug, seconds: 45, note: "brewing a cup of coffee"}
- {verb: toggle_on, object: CoffeeMachine, by: "*", contains: Cup, seconds: 45, note: "brewing a cup of coffee"}
- {verb: heat, object: Kettle, by: StoveBurner, seconds: 180, note: "boiling water"}
- {verb: heat, object: "*", by: Microwave, seconds: 60, note: "default microwave heating"}
- {verb: heat, object: "*", by: StoveBurner, seconds: 300, note: "default stove heating"}
- {verb: boil, object: "*", by: "*", seconds: 600, note: "default boiling"}
- {verb: heat, object: "*", by: "*", seconds: 120, note: "default heating"}
