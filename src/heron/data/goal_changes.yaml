# What the simulated human says when they change their mind (paper Algorithm 1,
# mode goal_change), per dish. Salad and chicken are the paper's own (Appendix G).
salad: "to make salad with tomato not apple"
baking: "bake it without the salt"
chicken with grilled vegetables: "to cook chicken with grilled potato only"
tomato pasta: "make the pasta and also add a potato"
coffee: "also make toast"
toast: "also make a cup of coffee"
breakfast: "just the coffee"
sandwich: "a sandwich without tomato"
fruit bowl: "a fruit bowl without tomato"
