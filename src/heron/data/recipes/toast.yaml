# Toast: a slice of bread browned in the toaster and served on a plate.
dish: toast
names: [toast]
groups: {}
shared:
  - {key: knife, do: pickup_Knife}
  - {key: bread, do: pickup_Bread, always: true}
  - {key: cut, do: slice_Bread, after: [bread, knife]}
  - {key: in_toaster, do: put_Bread_in_Toaster, after: [cut]}
  - {key: on, do: toggle_on_Toaster, after: [in_toaster]}
  - {key: off, do: toggle_off_Toaster, after: [on]}
  - {key: plate, do: pickup_Plate}
  - {key: serve, do: put_Bread_on_Plate, after: [off, plate]}
goal:
  always: ["Bread sliced", "Bread on Plate"]
