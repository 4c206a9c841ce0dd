"""The goal language: utterances -> goal conditions, and nothing silently dropped."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heron.decompose.goals import Contradiction, NotUnderstood, lexicon, read_goal
from heron.decompose.recipes import DecompositionError
from heron.tasks import GoalSpec

SALAD = {
    "Lettuce sliced",
    "Lettuce in Bowl",
    "Tomato sliced",
    "Tomato in Bowl",
    "Apple sliced",
    "Apple in Bowl",
}
NO_APPLE = (SALAD - {"Apple sliced", "Apple in Bowl"}) | {"Apple not in Bowl"}
WITH_EGG = SALAD | {"Egg sliced", "Egg in Bowl"}
EGG_NOT_APPLE = NO_APPLE | {"Egg sliced", "Egg in Bowl"}
COFFEE = {"Mug filled with Coffee"}
TOAST = {"Bread sliced", "Bread cooked", "Bread on Plate"}
BAKING = {
    "Mug cooked",
    "Mug on CounterTop",
    "Flour in Mug",
    "Sugar in Mug",
    "SaltShaker in Mug",
    "Egg in Mug",
}
CHICKEN = {"Pot cooked", "Chicken in Pot", "Potato sliced", "Potato in Pan", "Potato cooked",
           "Tomato sliced", "Tomato in Pan", "Tomato cooked"}  # fmt: skip
PASTA = {"Pasta cooked", "Pasta in Bowl", "Tomato sliced", "Tomato in Bowl"}
SANDWICH = {
    "Bread sliced",
    "Bread on Plate",
    "Lettuce sliced",
    "Lettuce on Plate",
    "Tomato sliced",
    "Tomato on Plate",
}
FRUIT = {"Apple in Bowl", "Tomato in Bowl"}

PHRASES = [
    # dishes and aliases
    ("make a salad", SALAD),
    ("salad", SALAD),
    ("I'd like a salad please", SALAD),
    ("could you please make me a salad?", SALAD),
    ("Hey, can you help me prepare a nice fresh salad", SALAD),
    ("make a cup of coffee", COFFEE),
    ("Make me a coffee", COFFEE),
    ("espresso please", COFFEE),
    ("make toast", TOAST),
    ("toast please", TOAST),
    ("to bake a bread", BAKING),
    ("bake a cake", BAKING),
    ("make a mug cake", BAKING),
    ("to cook chicken with grilled vegetable", CHICKEN),
    ("chicken with grilled vegetables", CHICKEN),
    ("to make tomato pasta", PASTA),
    ("can you help me cook spaghetti?", PASTA),
    ("make a sandwich", SANDWICH),
    ("make a fruit bowl", FRUIT),
    ("a bowl of fruit", FRUIT),
    ("make breakfast", COFFEE | TOAST),
    # compounds
    ("prepare coffee and toast", COFFEE | TOAST),
    ("make a salad and a coffee", SALAD | COFFEE),
    ("a coffee, a toast", COFFEE | TOAST),
    ("make a salad then toast", SALAD | TOAST),
    ("coffee and then a sandwich", COFFEE | SANDWICH),
    (
        "make a salad and put the potato in the fridge",
        SALAD | {"Potato in Fridge", "Fridge closed"} - {"Fridge closed"},
    ),
    ("slice the bread and make coffee", {"Bread sliced"} | COFFEE),
    # add
    ("salad with egg", WITH_EGG),
    ("a salad with an egg", WITH_EGG),
    ("salad, add an egg", WITH_EGG),
    ("salad with extra egg", WITH_EGG),
    ("salad plus egg", WITH_EGG),
    ("an egg salad", WITH_EGG),
    ("salad including potato", SALAD | {"Potato sliced", "Potato in Bowl"}),
    ("salad with egg and potato", WITH_EGG | {"Potato sliced", "Potato in Bowl"}),
    ("make the pasta and also add a potato", PASTA | {"Potato sliced", "Potato in Bowl"}),
    # remove
    ("salad without apple", NO_APPLE),
    ("salad without the apple", NO_APPLE),
    ("salad, no apple", NO_APPLE),
    ("salad not apple", NO_APPLE),
    ("I want a salad but skip the apple", NO_APPLE),
    ("salad, hold the apple", NO_APPLE),
    ("salad, leave out the apple", NO_APPLE),
    ("salad minus the apple", NO_APPLE),
    ("salad except apple", NO_APPLE),
    ("salad but no apple", NO_APPLE),
    ("salad, omit the apple", NO_APPLE),
    ("a salad without apples", NO_APPLE),
    (
        "salad without apple and tomato",
        (NO_APPLE - {"Tomato sliced", "Tomato in Bowl"}) | {"Tomato not in Bowl"},
    ),
    (
        "a sandwich without tomatoes",
        (SANDWICH - {"Tomato sliced", "Tomato on Plate"}) | {"Tomato not on Plate"},
    ),
    ("a fruit bowl without tomato", {"Apple in Bowl", "Tomato not in Bowl"}),
    ("bake it without the salt", (BAKING - {"SaltShaker in Mug"}) | {"SaltShaker not in Mug"}),
    # swap
    ("salad with tomato not apple", NO_APPLE),
    ("to make salad with tomato not apple", NO_APPLE),
    ("salad with egg instead of apple", EGG_NOT_APPLE),
    ("a salad, egg instead of apple", EGG_NOT_APPLE),
    ("salad with egg rather than apple", EGG_NOT_APPLE),
    ("replace the apple with an egg in the salad", EGG_NOT_APPLE),
    ("salad, replace apple with egg", EGG_NOT_APPLE),
    ("salad, swap the apple for an egg", EGG_NOT_APPLE),
    (
        "to cook chicken with grilled potato only",
        {"Pot cooked", "Chicken in Pot", "Potato sliced", "Potato in Pan", "Potato cooked"},
    ),
    ("salad with only lettuce", {"Lettuce sliced", "Lettuce in Bowl"}),
    (
        "just lettuce and tomato in the salad",
        {"Lettuce sliced", "Lettuce in Bowl", "Tomato sliced", "Tomato in Bowl"},
    ),
    # direct commands
    ("slice the bread", {"Bread sliced"}),
    ("cut the tomato", {"Tomato sliced"}),
    ("chop the lettuce and the tomato", {"Lettuce sliced", "Tomato sliced"}),
    ("put the apple in the fridge", {"Apple in Fridge"}),
    ("place the mug on the plate", {"Mug on Plate"}),
    ("put the apple and the tomato in the fridge", {"Apple in Fridge", "Tomato in Fridge"}),
    ("put the apple in the fridge and the tomato in the bowl", {"Apple in Fridge", "Tomato in Bowl"}),
    ("take the apple out of the fridge", {"Apple not in Fridge"}),
    ("cook an egg", {"Egg cooked"}),
    ("fry an egg", {"Egg cooked", "Egg in Pan"}),
    ("boil an egg", {"Egg cooked", "Egg in Pot"}),
    ("microwave the potato", {"Potato cooked"}),
    ("heat the mug in the microwave", {"Mug cooked", "Mug in Microwave"}),
    ("heat a mug of water in the microwave", {"Mug cooked", "Mug in Microwave", "Mug filled with Water"}),
    ("fill the mug with water", {"Mug filled with Water"}),
    ("toast the bread", {"Bread sliced", "Bread cooked"}),
    ("turn off the stove", {"StoveBurner switched off"}),
    ("switch on the toaster", {"Toaster switched on"}),
    ("open the fridge", {"Fridge open"}),
    ("close the microwave", {"Microwave closed"}),
    ("bring me an apple", {"Apple on CounterTop"}),
    ("grab the knife", {"Knife on CounterTop"}),
    # plurals and quantities
    ("toast two slices of bread", {"Bread sliced", "Bread cooked"}),
    ("slice two tomatoes", {"Tomato sliced"}),
    ("a fruit bowl with two apples", FRUIT),
    ("put 3 potatoes in the bowl", {"Potato in Bowl"}),
    ("cook a couple of eggs", {"Egg cooked"}),
]

ERRORS = [
    ("make a frittata", "frittata"),
    ("salad with tomatoe", "tomatoe"),
    ("make a salda", "salda"),
    ("make sushi", "sushi"),
    ("wash the apple", "wash"),
    ("put the apple", "needs a place"),
    ("slice", "needs an object"),
    ("tomato", "what to do with the tomato"),
    ("without apple", "what to do with the apple"),
    ("salad with pasta", "no place for Pasta"),
    ("salad without lettuce, tomato and apple", "nothing left"),
    ("make a salad quickly with a flamingo", "flamingo"),
    ("replace the apple", "replace X with Y"),
]


@pytest.mark.parametrize(("utterance", "expected"), PHRASES)
def test_phrasings_give_their_goal_conditions(utterance, expected):
    assert {str(c) for c in read_goal(utterance).conditions} == expected


def test_the_suite_covers_the_issue():
    assert len(PHRASES) + len(ERRORS) >= 80


@pytest.mark.parametrize(("utterance", "named"), ERRORS)
def test_what_is_not_understood_is_named(utterance, named):
    with pytest.raises(DecompositionError) as err:
        read_goal(utterance)
    assert named in str(err.value) and "\n" not in str(err.value)


def test_typos_suggest_the_closest_known_words():
    with pytest.raises(NotUnderstood, match=r"'tomatoe' \(did you mean: tomato"):
        read_goal("salad with tomatoe")
    with pytest.raises(NotUnderstood, match=r"'salda' \(did you mean: salad"):
        read_goal("make a salda")


def test_a_word_like_no_known_word_gets_no_suggestion():
    """'bannana' shares only 'an' with 'pan' and 'bake': suggesting them would mislead."""
    with pytest.raises(NotUnderstood) as err:
        read_goal("make a bannana salad")
    assert "'bannana';" in str(err.value) and "did you mean" not in str(err.value)


def test_quantities_are_reported_not_dropped():
    goal = read_goal("a fruit bowl with two apples")
    assert goal.quantities == (("Apple", 2),)
    assert read_goal("make three salads").quantities == (("salad", 3),)
    assert read_goal("make 2 coffees and toast").quantities == (("coffee", 2),)
    assert read_goal("make one salad").quantities == ()
    assert read_goal("make toast and a sandwich").quantities == (("Bread", 2),)  # one bread for both
    with pytest.raises(NotUnderstood, match="'0 salads': nothing to make"):
        read_goal("make 0 salads")


CURRENT = GoalSpec(dish="salad", dishes=("salad",), items=("Lettuce", "Tomato", "Apple"))


@pytest.mark.parametrize(
    ("utterance", "expected"),
    [
        ("add an egg", WITH_EGG),
        ("also add an egg", WITH_EGG),
        ("no apple", NO_APPLE),
        ("without the apple please", NO_APPLE),
        ("egg instead of apple", EGG_NOT_APPLE),
        ("make a cup of coffee", COFFEE),
        ("and slice the bread", SALAD | {"Bread sliced"}),
    ],
)
def test_goal_changes_modify_the_current_goal(utterance, expected):
    assert {str(c) for c in read_goal(utterance, current=CURRENT).conditions} == expected


@pytest.mark.parametrize(
    "utterance",
    ["also make coffee", "make a coffee too", "and a coffee", "make coffee as well", "add a coffee"],
)
def test_a_dish_named_as_an_addition_joins_the_dishes_wanted(utterance):
    """Said during a salad without apple: the coffee is added, the salad kept as it was changed."""
    salad = read_goal("make a salad without apple")
    both = read_goal(utterance, current=salad)
    assert both.dishes == ("salad", "coffee") and {str(c) for c in both.conditions} == NO_APPLE | COFFEE


@pytest.mark.parametrize("utterance", ["make coffee", "make coffee instead", "make a coffee instead please"])
def test_a_dish_named_alone_replaces_the_dishes_wanted(utterance):
    both = read_goal(utterance, current=read_goal("make a salad"))
    assert both.dishes == ("coffee",) and {str(c) for c in both.conditions} == COFFEE


def test_an_ingredient_change_goes_to_the_dish_that_has_it():
    """The apple is the salad's, whatever the order the dishes were named in."""
    named_first = read_goal("make a salad and coffee without apple")
    assert {str(c) for c in named_first.conditions} == NO_APPLE | COFFEE
    both = read_goal("also make coffee", current=read_goal("make a salad"))
    assert {str(c) for c in read_goal("no apple", current=both).conditions} == NO_APPLE | COFFEE
    assert {str(c) for c in read_goal("add an egg", current=both).conditions} == WITH_EGG | COFFEE


@pytest.mark.parametrize(
    ("utterance", "named"),
    [
        ("make a salad without a knife", "the salad cannot be made without the Knife: it needs it for"),
        ("make a salad without the bowl", "the salad cannot be made without the Bowl"),
        ("make toast without bread", "the toast cannot be made without the Bread"),
        ("make coffee without a mug", "the coffee cannot be made without the Mug"),
        ("make a salad without salad", "'salad' is a dish: name an ingredient to leave out"),
        ("make a salad and a sandwich", "the salad and the sandwich need the Lettuce in the Bowl and on the"),
        ("make a salad and put the apple in the fridge", "the goal needs the Apple in the Bowl and in the"),
    ],
)
def test_leaving_out_what_cannot_be_left_out_is_an_error(utterance, named):
    with pytest.raises(NotUnderstood) as err:
        read_goal(utterance)
    assert named in str(err.value)


def test_a_change_builds_on_the_previous_change():
    first = read_goal("salad without apple")
    second = read_goal("add an egg", current=first)
    assert {str(c) for c in second.conditions} == EGG_NOT_APPLE - {"Apple not in Bowl"} | set()
    assert "Apple" not in second.items


WORDS = [*sorted({w for w in lexicon() if " " not in w}), "frittata", "zorp", "quickly", "blue"]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=7))
def test_random_words_are_understood_fully_or_reported(words):
    """Either every object named ends up in a goal condition, or the error names what was not understood."""
    text = " ".join(words)
    try:
        goal = read_goal(text)
    except DecompositionError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    in_goal = {x for c in goal.conditions for x in (c.obj, c.target)}
    readings = {w: {k for k, _ in lexicon()[w]} for w in words}
    # a word that reads only as an object must be honoured by a condition
    only_objects = {t for w in words if readings[w] == {"obj"} for _, t in lexicon()[w]}
    assert only_objects <= in_goal, (text, only_objects - in_goal)
    assert goal.conditions


def test_nothing_said_is_dropped_extra_repeats_and_symbols():
    """'extra tomato' in a salad that has one: counted as two (the one-per-type note says so);
    a dish named twice is counted as the dish twice, not each ingredient twice; an emoji or
    an accented word is reported, not silently removed; '+' and '&' read as 'and'."""
    assert dict(read_goal("make a salad with extra tomato").quantities) == {"Tomato": 2}
    twice = read_goal("make a salad and a salad")
    assert dict(twice.quantities) == {"salad": 2} and twice.dishes == ("salad",)
    assert dict(read_goal("make two salads and a salad").quantities) == {"salad": 3}
    for utterance, named in (("make a salad 🥗", "'🥗'"), ("make a café", "'café'")):
        with pytest.raises(NotUnderstood, match=f"did not understand {named}"):
            read_goal(utterance)
    assert read_goal("salad + coffee").dishes == read_goal("salad & coffee").dishes == ("salad", "coffee")


@pytest.mark.parametrize(
    ("utterance", "first", "second", "item"),
    [
        ("make a salad with apple and without apple", "with apple", "without apple", "Apple"),
        ("make a salad without apple but with apple", "without apple", "with apple", "Apple"),
        ("make an apple salad without apple", "apple salad", "without apple", "Apple"),
        ("make a salad with apple and tomato, no tomato", "with apple and tomato", "no tomato", "Tomato"),
        (
            "make a salad with apple instead of tomato and with tomato",
            "apple instead of tomato",
            "with tomato",
            "Tomato",
        ),
        ("make a salad with apple and a salad without apple", "with apple", "without apple", "Apple"),
        ("make a salad with apple and coffee without apple", "with apple", "without apple", "Apple"),
    ],
)
def test_an_ingredient_asked_in_and_out_is_a_contradiction_quoting_both(utterance, first, second, item):
    """Both phrases in the user's words and order; neither silently wins (the apple was
    dropped whatever the order)."""
    with pytest.raises(Contradiction) as err:
        read_goal(utterance)
    assert str(err.value).startswith(f"'{first}' and '{second}' contradict each other")
    assert f"with and without the {item}; keep only one of the two" in str(err.value)


def test_a_contradiction_in_a_change_of_goal_is_an_error_and_leaving_out_is_not_one():
    """Leaving out what the current goal has is a change, not a contradiction."""
    current = read_goal("make a salad with apple")
    assert "Apple" not in read_goal("without apple", current=current).items
    with pytest.raises(Contradiction, match="'add apple' and 'no apple' contradict"):
        read_goal("add apple, no apple", current=current)


@pytest.mark.parametrize(
    ("utterance", "named"),
    [
        # the dish's plan uses them: not "the coffee has no CoffeeMachine; it can take: none"
        (
            "make coffee without coffee machine",
            "the coffee cannot be made without the CoffeeMachine: it needs it for 'Mug filled with Coffee'",
        ),
        (
            "make toast without a knife",
            "the toast cannot be made without the Knife: it needs it for 'Bread sliced'",
        ),
        (
            "make toast without toaster",
            "the toast cannot be made without the Toaster: HERON may use it for 'Bread cooked' and "
            "cannot leave a tool or appliance out of a plan; leave out an ingredient instead "
            "(the toast takes: none)",
        ),
        # not a tool the coffee uses: still "nothing to leave out"
        (
            "make coffee without a toaster",
            "nothing to leave out: the coffee has no Toaster; it can take: none",
        ),
    ],
)
def test_leaving_out_a_tool_or_appliance_the_dish_uses_says_it_cannot_be_made_without_it(utterance, named):
    with pytest.raises(NotUnderstood) as err:
        read_goal(utterance)
    assert str(err.value) == named


@pytest.mark.parametrize(
    ("utterance", "named"),
    [
        ("don't make a salad", "'don't make a salad': HERON plans what to make, not what not to make"),
        ("do not make a salad", "'do not make a salad': HERON plans what to make, not what not to make"),
        ("never slice the tomato", "'never slice the tomato': HERON plans what to make, not what not"),
        ("make a salad don't", "'don't' needs what to leave out, e.g. 'don't add tomato'"),
        ("make a salad without", "'without' needs what to add or leave out after it, e.g. 'without tomato'"),
        ("make a salad with", "'with' needs what to add or leave out after it, e.g. 'with tomato'"),
        ("make a salad zorp's", "did not understand 'zorp's'"),  # the user's word, not 'zorps'
    ],
)
def test_negations_and_dangling_changes_are_errors_in_the_users_own_words(utterance, named):
    """'did not understand 'dont'' quoted a word the user did not type; a negated dish or a
    'without' with nothing after it was misread or silently ignored."""
    with pytest.raises(NotUnderstood) as err:
        read_goal(utterance)
    assert str(err.value).startswith(named)


def test_a_negation_before_an_ingredient_leaves_it_out_and_a_trailing_too_adds():
    assert {str(c) for c in read_goal("make a salad, don't tomato").conditions} == {
        str(c) for c in read_goal("make a salad without tomato").conditions
    }
    assert read_goal("make a salad with apple too").items == read_goal("make a salad with apple").items
