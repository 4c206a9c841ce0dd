# The paper's Task 1. Every ingredient is fetched, sliced and put in the bowl.
dish: salad
names: [salad]
groups:
  ingredients: {default: [Lettuce, Tomato, Apple], variable: true}
extras: [Egg, Potato, Bread, Cucumber, Carrot, Onion]
shared:
  - {key: knife, do: pickup_Knife}
  - {key: bowl, do: pickup_Bowl}
per_item:
  ingredients:
    - {key: fetch, do: "pickup_{item}"}
    - {key: cut, do: "slice_{item}", after: [fetch, knife]}
    - {key: add, do: "put_{item}_in_Bowl", after: [cut, bowl]}
goal:
  ingredients: ["{item} sliced", "{item} in Bowl"]
  excluded: ["{item} not in Bowl"]
