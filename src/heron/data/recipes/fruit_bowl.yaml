# A fruit (or vegetable) bowl: whole pieces gathered in a bowl, nothing cut.
dish: fruit bowl
names: [fruit bowl, fruit, vegetable bowl, veggie bowl]
groups:
  pieces: {default: [Apple, Tomato], variable: true}
extras: [Potato, Lettuce, Egg, Bread]
shared:
  - {key: bowl, do: pickup_Bowl}
per_item:
  pieces:
    - {key: fetch, do: "pickup_{item}"}
    - {key: add, do: "put_{item}_in_Bowl", after: [fetch, bowl]}
goal:
  pieces: ["{item} in Bowl"]
  excluded: ["{item} not in Bowl"]
