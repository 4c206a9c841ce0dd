# The paper's four benchmark tasks (Section 5) on AI2-THOR kitchens. Ingredients that
# AI2-THOR does not have are stood in for by an object of similar size and handling,
# relabelled in a benchmark copy of the scene (paper Appendix B.1):
#   Flour  <- Bottle        (a bottle-sized container on FloorPlan1's shelf)
#   Sugar  <- PepperShaker  (a small shaker on the counter, like the salt)
#   Chicken <- Bread        (a loaf: graspable, about the size of a chicken breast)
#   Pasta  <- Bread         (a loaf standing in for a pack of pasta)
tasks:
  salad:
    title: Task 1 (Salad preparation)
    goal: "to make a salad"
    scene: FloorPlan1
    goal_change: "to make salad with tomato not apple"
  baking:
    title: Task 2 (Baking)
    goal: "to bake a bread"
    scene: FloorPlan1
    proxies: {Bottle: Flour, PepperShaker: Sugar}
    goal_change: "bake it without the salt"
  chicken:
    title: Task 3 (Chicken with grilled vegetables)
    goal: "to cook chicken with grilled vegetable"
    scene: FloorPlan1
    proxies: {Bread: Chicken}
    goal_change: "to cook chicken with grilled potato only"
  pasta:
    title: Task 4 (Pasta preparation)
    goal: "to make tomato pasta"
    scene: FloorPlan1
    proxies: {Bread: Pasta}
    goal_change: "make the pasta and also add a potato"
