"""The embedded decomposer: goals as conditions, planned from the symbolic world's action model.

A recipe (`heron/data/recipes/*.yaml`) names its dish and aliases, its ingredient
groups (defaults, which group takes extra ingredients, which extras fit) and its goal
conditions per group (`"{item} sliced"`, `"{item} in Bowl"`), always, and for a left
out ingredient. No per-step templates: `heron.decompose.goals` reads the utterance
into conditions, `heron.decompose.planner` finds the sub-tasks that reach them from
the world's state, and the graph is executed in the symbolic world before it is
returned (a graph that fails there is an error, never a schedule).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import TYPE_CHECKING, Any

import yaml

from heron.errors import HeronError, InputFileError, closest_names
from heron.scene import Scene
from heron.tasks import Condition, GoalSpec, TaskGraph

if TYPE_CHECKING:
    from heron.decompose.goals import DishOrder
    from heron.world import World


class DecompositionError(HeronError):
    """The goal could not be understood or cannot be made in this scene."""


@cache
def recipes() -> dict[str, dict[str, Any]]:
    """All bundled recipes by dish name (each checked against `RECIPE_KEYS`)."""
    folder = resources.files("heron.data") / "recipes"
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".yaml"):
            recipe = yaml.safe_load(entry.read_text(encoding="utf-8"))
            check_recipe(recipe, str(entry))
            out[recipe["dish"]] = recipe
    return out


#: The keys of a recipe file, the type each must have, and whether it is required.
RECIPE_KEYS: dict[str, tuple[type, bool]] = {
    "dish": (str, True),
    "names": (list, True),
    "goal": (dict, True),
    "groups": (dict, False),
    "extras": (list, False),
}


def check_recipe(recipe: object, where: str) -> None:
    """A clear error naming the file and the key when a recipe does not have the schema
    (a renamed key used to crash planning with `KeyError: 'names'`)."""
    if not isinstance(recipe, dict):
        raise InputFileError(f"recipe file {where}: expected a mapping of {', '.join(RECIPE_KEYS)}")
    unknown = sorted(str(k) for k in recipe if k not in RECIPE_KEYS)
    for key, (kind, required) in RECIPE_KEYS.items():
        if key not in recipe:
            if required:
                hint = f" (unknown keys: {', '.join(unknown)})" if unknown else ""
                raise InputFileError(
                    f"recipe file {where}: missing key {key!r}{hint}; "
                    f"a recipe has {', '.join(k for k, (_, r) in RECIPE_KEYS.items() if r)}"
                )
        elif not isinstance(recipe[key], kind):
            raise InputFileError(f"recipe file {where}: {key!r} must be a {kind.__name__}")
    if unknown:
        raise InputFileError(
            f"recipe file {where}: unknown key {unknown[0]!r}; a recipe has {', '.join(RECIPE_KEYS)}"
        )


def parse_goal(utterance: str, current: GoalSpec | None = None) -> GoalSpec:
    """The utterance as goal conditions (see `heron.decompose.goals`)."""
    from heron.decompose.goals import read_goal

    return read_goal(utterance, current)


def dish_conditions(order: DishOrder, current: GoalSpec | None) -> tuple[list[Condition], list[str]]:
    """A dish's conditions with its ingredient changes applied, and the ingredients chosen."""
    recipe = recipes()[order.name]
    spec = recipe.get("groups", {})
    groups = {name: list(g["default"]) for name, g in spec.items()}
    variable = [name for name, g in spec.items() if g.get("variable")]
    fixed = {i for name, g in spec.items() if not g.get("variable") for i in g["default"]}
    if current is not None and order.name in (current.dishes or (current.dish,)) and variable:
        groups[variable[0]] = [i for i in current.items if i not in fixed and _fits(recipe, i)]
    known = {i for items in groups.values() for i in items}
    allowed = {i for g in spec.values() for i in g["default"]} | set(recipe.get("extras", []))
    for item in order.include:
        if item not in allowed | known:
            raise DecompositionError(
                f"{order.name} has no place for {item}; it takes: {', '.join(sorted(allowed)) or 'nothing'}"
            )
    if variable:
        target = variable[0]
        if order.only and order.include:
            groups[target] = [i for i in dict.fromkeys(order.include) if i not in fixed]
        else:
            groups[target] += [i for i in dict.fromkeys(order.include) if i not in known]
    for name in groups:
        groups[name] = [i for i in groups[name] if i not in order.exclude]
    if spec and not any(groups.values()):
        raise DecompositionError(f"nothing left to make: the {order.name} would have no ingredient left")
    goal = recipe["goal"]
    conditions = [Condition.parse(c) for c in goal.get("always", [])]
    items: list[str] = []
    for name, members in groups.items():
        for item in members:
            items.append(item)
            conditions += [Condition.parse(c.format(item=item)) for c in goal.get(name, [])]
    for item in order.exclude:
        conditions += [Condition.parse(c.format(item=item)) for c in goal.get("excluded", [])]
    return conditions, items


def _fits(recipe: dict, item: str) -> bool:
    return item in ingredients(recipe)


def required_objects(recipe: dict) -> set[str]:
    """The objects a recipe's goal always names (toast's Bread, a salad's Bowl): never left out."""
    goal = recipe["goal"]
    grouped = (c for name in recipe.get("groups", {}) for c in goal.get(name, []))
    templates = [*goal.get("always", []), *grouped]
    conditions = [Condition.parse(t.format(item="X")) for t in templates]
    return {n for c in conditions for n in (c.obj, c.target) if n and n != "X"}


def ingredients(recipe: dict) -> set[str]:
    """Every ingredient a recipe can take: its groups' defaults and its extras."""
    spec = recipe.get("groups", {})
    return {i for g in spec.values() for i in g["default"]} | set(recipe.get("extras", []))


def needed_types(utterance: str, current: GoalSpec | None = None) -> list[str]:
    """The object types a goal's conditions name (what stand-ins must supply), in order."""
    from heron.data_tables import data_table

    liquids = set(data_table("goal_language.yaml")["liquids"].values())
    goal = parse_goal(utterance, current)
    names = (t for c in goal.conditions for t in (c.obj, c.target) if t and t[0].isupper())
    return list(dict.fromkeys(t for t in names if t not in liquids))


@dataclass
class RecipeDecomposer:
    """The default decomposer; `work_area` must match the estimator's if given.

    `world` (a goal change) plans from that state instead of the scene's initial one.
    """

    work_area: str | None = None

    def decompose(
        self, utterance: str, scene: Scene, current: GoalSpec | None = None, world: World | None = None
    ) -> TaskGraph:
        from heron.decompose.planner import plan_goal

        goal = parse_goal(utterance, current)
        return plan_goal(goal, scene, self.work_area, world, allow_empty=world is not None)


def missing_message(scene: Scene, missing: list[str], needed: list[str], utterance: str) -> str:
    """'scene X has no Pasta ...' with the exact command that works through stand-ins, if any."""
    from heron.standins import plan_standins

    head = f"scene {scene.name} has no {', '.join(missing)}"
    try:
        chosen = plan_standins(scene, needed)
    except HeronError:
        change = (
            "a goal with nothing to slice (slicing needs a Knife)"
            if missing[0] == "Knife"
            else f"change the goal (e.g. 'without {missing[0].lower()}')"
        )
        return (
            f"{head} and no stand-in for it; scene has: "
            f"{closest_names(missing[0], scene.types(), limit=100)}. Choose another kitchen or {change}"
        )
    using = ", ".join(f"{old} as {new}" for new, old in chosen.items())
    return (
        f"{head}; stand-ins can supply {'them' if len(missing) > 1 else 'it'} ({using}): "
        f'heron plan "{utterance}" --scene {scene.name} --standins'
    )


#: The command-line advice `missing_message` ends with (the kitchen is group 1).
_CLI_ADVICE = re.compile(r': heron plan ".*" --scene (\S+) --standins$', re.DOTALL)


def missing_part(message: str) -> str | None:
    """What `missing_message` says is missing and who stands in, without its command-line
    advice; None for any other message."""
    found = _CLI_ADVICE.search(message)
    return message[: found.start()] if found else None


def for_console(message: str) -> str:
    """`message` with `missing_message`'s command-line advice said as the console's
    choice: the kitchen "FloorPlanN+standins", which a dish the Dish list offers "with
    stand-ins" starts in. Any other message is returned as it is."""
    return _CLI_ADVICE.sub(
        lambda m: (
            f': choose the kitchen "{m.group(1)}+standins" (pick the dish where the Dish list '
            'offers it "with stand-ins": the session starts there)'
        ),
        message,
    )
