# The paper's Task 2: a mug cake. Ingredients go into the mug, which is heated in the microwave.
dish: baking
names: [bake, baking, cake, mug cake, bread]
groups:
  ingredients: {default: [Flour, Sugar, SaltShaker, Egg], variable: true}
extras: [Apple]
shared:
  - {key: mug, do: pickup_Mug}
  - {key: open_mw, do: open_Microwave}
  - {key: into_mw, do: put_Mug_in_Microwave, after: [ingredients.add, open_mw]}
  - {key: close_mw, do: close_Microwave, after: [into_mw]}
  - {key: heat, do: Heat_Mug_by_Microwave, after: [close_mw]}
  - {key: reopen, do: open_Microwave, after: [heat]}
  - {key: take, do: pickup_Mug, after: [reopen]}
  - {key: serve, do: put_Mug_on_CounterTop, after: [take]}
per_item:
  ingredients:
    - {key: fetch, do: "pickup_{item}"}
    # chain: ingredients go in one after another, each mixed in before the next (paper Task 2)
    - {key: add, do: "put_{item}_in_Mug", after: [fetch, mug], chain: true}
goal:
  ingredients: ["{item} in Mug"]
  always: ["Mug cooked", "Mug on CounterTop"]
  excluded: ["{item} not in Mug"]
