# The paper's Task 3: chicken stewed in a pot, vegetables grilled in a pan.
dish: chicken with grilled vegetables
names: [chicken]
groups:
  main: {default: [Chicken]}
  vegetables: {default: [Potato, Tomato], variable: true}
extras: [Apple, Egg, Bread]
shared:
  - {key: knife, do: pickup_Knife}
  - {key: pot, do: pickup_Pot}
  - {key: pan, do: pickup_Pan}
  - {key: pot_on, do: put_Pot_on_StoveBurner, after: [main.add]}
  - {key: heat_pot, do: Heat_Pot_by_StoveBurner, after: [pot_on]}
  - {key: pan_on, do: put_Pan_on_StoveBurner, after: [vegetables.add]}
  - {key: heat_pan, do: Heat_Pan_by_StoveBurner, after: [pan_on]}
per_item:
  main:
    - {key: fetch, do: "pickup_{item}"}
    - {key: add, do: "put_{item}_in_Pot", after: [fetch, pot]}
  vegetables:
    - {key: fetch, do: "pickup_{item}"}
    - {key: cut, do: "slice_{item}", after: [fetch, knife]}
    - {key: add, do: "put_{item}_in_Pan", after: [cut, pan]}
goal:
  main: ["{item} in Pot"]
  vegetables: ["{item} sliced", "{item} in Pan"]
  always: ["Pot cooked"]
  excluded: ["{item} not in Pan"]
