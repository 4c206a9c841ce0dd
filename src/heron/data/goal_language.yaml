# How people say goals (heron/decompose/goals.py). Every word of an utterance must be
# one of these, an object word (vocabulary.yaml), a dish name (recipes/*.yaml) or a
# number; anything else is reported, never skipped. Phrases match longest first.
filler: [a, an, the, please, pls, some, me, i, id, im, would, like, love, want, wanna, need, to, for,
         you, can, could, will, help, my, us, we, just, now, kindly, thanks, thank, hey, hi, hello,
         lets, let, go, ahead, little, bit, fresh, nice, quick, quickly, simple, tasty, it, them,
         that, this, be, get me, do, is, are, of, our, your, ok, okay, so, oh, actually, maybe,
         really, grilled, vegetable, vegetables, veggies, one, plate of, there, here, some more,
         also make, also prepare, also cook, instead]
# Verbs before a dish ("make a salad", "bake a cake").
dish_verbs: [make, prepare, cook, bake, fix, whip up, put together, have, get, serve, give, eat]
# Clause joiners: a new part of the goal.
joiners: [and, then, after that, afterwards, also, plus, but, and also, next, finally, first, ",", ";", and then, as well as]
# Joiners that say an order: the part after one is done after the parts before it (its
# every step waits for their last steps); the others ("and", ",") leave the order free.
ordered_joiners: [then, and then, after that, afterwards, next, finally]
# In a change of goal, a dish named with one of these words (or after a leading "and") is
# added to the dishes already wanted ("also make coffee", "a coffee too"); a dish named
# without them replaces them ("make coffee", "make coffee instead").
adds_to_goal: [also, too, as well, add, plus, another, additionally, in addition, on top]
# Changes to a dish's ingredients.
add: [with, add, extra, more, plus, also add, and add, including, include, put in, throw in, and some,
      too, as well, also with]
remove: [without, "no", not, skip, leave out, hold the, hold, minus, except, but no, remove, take out,
         omit, drop, forget, forget the, dont add, do not add, dont put, do not put, nothing, none,
         exclude, excluding, free of, but not, and no]
# Before a dish or a command ("don't make a salad"): an error (a goal says what to make);
# before an ingredient, the same as `remove`.
negation: [dont, do not, never]
only: [only, just]
instead: [instead of, rather than, in place of, in stead of]
replace: [replace, swap, substitute, switch]
# After 'replace X': the word before the new ingredient.
replace_with: [for, by]
# Direct commands on objects: the conditions they ask for ({o}: the object, {t}: the place).
commands:
  slice: {words: [slice, cut, chop, dice, cut up, chop up], conditions: ["{o} sliced"]}
  put: {words: [put, place, set, move, store, keep, leave, drop], needs_place: true,
        conditions: ["{o} {prep} {t}"]}
  take_out: {words: [take out, remove, get out, take], from_place: true, conditions: ["{o} not {prep} {t}"]}
  fetch: {words: [bring, fetch, get, grab, pick up, hand me, give me, pass me, pass],
          conditions: ["{o} on CounterTop"]}
  cook: {words: [cook, heat, warm, warm up, heat up, microwave, roast, bake], conditions: ["{o} cooked"]}
  fry: {words: [fry], conditions: ["{o} cooked", "{o} in Pan"]}
  boil: {words: [boil], conditions: ["{o} cooked", "{o} in Pot"]}
  toast: {words: [toast], conditions: ["{o} sliced", "{o} cooked"]}
  open: {words: [open], conditions: ["{o} open"]}
  close: {words: [close, shut], conditions: ["{o} closed"]}
  switch_on: {words: [turn on, switch on, start], conditions: ["{o} switched on"]}
  switch_off: {words: [turn off, switch off, stop], conditions: ["{o} switched off"]}
  fill: {words: [fill], conditions: ["{o} filled with {t}"], with_liquid: true}
# Prepositions before the place of a command.
places: {in: in, into: in, inside: in, "on": "on", onto: "on", "on top of": "on", from: from, "out of": from,
         by: by, using: by, with: by}
# "slices of bread" and "a mug of water": what the phrase adds to the object named next.
portions: {slice of: sliced, slices of: sliced, piece of: sliced, pieces of: sliced}
liquids: {water: Water, coffee: Coffee}
# A vessel and what is in it: the object, and the liquid it must be filled with.
vessels: {mug of water: [Mug, Water], cup of water: [Cup, Water], glass of water: [Cup, Water],
          pot of water: [Pot, Water], kettle of water: [Kettle, Water]}
numbers: {two: 2, three: 3, four: 4, five: 5, six: 6, a couple of: 2, a few: 3, several: 3, double: 2,
          both: 2}
