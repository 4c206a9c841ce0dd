# A sandwich: sliced bread on a plate with sliced fillings on top.
dish: sandwich
names: [sandwich]
groups:
  fillings: {default: [Lettuce, Tomato], variable: true}
extras: [Egg, Potato, Apple]
shared:
  - {key: knife, do: pickup_Knife}
  - {key: bread, do: pickup_Bread, always: true}
  - {key: cut_bread, do: slice_Bread, after: [bread, knife]}
  - {key: plate, do: pickup_Plate}
  - {key: base, do: put_Bread_on_Plate, after: [cut_bread, plate]}
per_item:
  fillings:
    - {key: fetch, do: "pickup_{item}"}
    - {key: cut, do: "slice_{item}", after: [fetch, knife]}
    - {key: add, do: "put_{item}_on_Plate", after: [cut, base]}
goal:
  always: ["Bread sliced", "Bread on Plate"]
  fillings: ["{item} sliced", "{item} on Plate"]
  excluded: ["{item} not on Plate"]
