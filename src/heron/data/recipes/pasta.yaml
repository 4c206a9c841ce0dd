# The paper's Task 4: pasta boiled in a pot while the tomato sauce is prepared.
dish: tomato pasta
names: [pasta, spaghetti]
groups:
  pasta: {default: [Pasta]}
  sauce: {default: [Tomato], variable: true}
extras: [Potato, Egg, Lettuce]
shared:
  - {key: knife, do: pickup_Knife}
  - {key: bowl, do: pickup_Bowl}
  - {key: pot, do: pickup_Pot}
  - {key: pot_on, do: put_Pot_on_StoveBurner, after: [pot]}
  - {key: heat, do: Heat_Pot_by_StoveBurner, after: [pot_on]}
per_item:
  pasta:
    - {key: fetch, do: "pickup_{item}"}
    - {key: add, do: "put_{item}_in_Pot", after: [fetch, pot_on]}
    - {key: boil, do: "Boil_{item}_by_Pot", after: [add, heat]}
    - {key: serve, do: "put_{item}_in_Bowl", after: [boil, bowl]}
  sauce:
    - {key: fetch, do: "pickup_{item}"}
    - {key: cut, do: "slice_{item}", after: [fetch, knife]}
    - {key: add, do: "put_{item}_in_Bowl", after: [cut, bowl]}
goal:
  pasta: ["{item} cooked", "{item} in Bowl"]
  sauce: ["{item} sliced", "{item} in Bowl"]
  excluded: ["{item} not in Bowl"]
