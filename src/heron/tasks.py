"""The action space, sub-tasks, task graphs, and grounding of sub-tasks in a scene.

Sub-task names follow the paper: `pickup_Tomato`, `put_Tomato_in_Bowl`,
`Heat_Mug_by_Microwave`, `toggle_on_StoveBurner`, and a repeated action carries a
suffix (`open_Microwave_2`). Verbs are case-insensitive; object types are AI2-THOR's.
"""

from __future__ import annotations

import re
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, model_validator

from heron.dag import Dag, find_cycle
from heron.errors import GraphError, TaskError, closest_names
from heron.limits import env_name, limit
from heron.model import Frozen, first_duplicate
from heron.scene import Scene

if TYPE_CHECKING:
    import networkx as nx

Verb = Literal[
    "pickup", "put_on", "put_in", "open", "close", "slice", "heat", "boil",
    "toggle_on", "toggle_off",
]  # fmt: skip
VERBS: tuple[str, ...] = Verb.__args__  # type: ignore[attr-defined]
#: How each verb is spelled in a name; `{o}` the object, `{t}` the target.
_FORMATS: dict[str, str] = {
    "pickup": "pickup_{o}",
    "put_on": "put_{o}_on_{t}",
    "put_in": "put_{o}_in_{t}",
    "open": "open_{o}",
    "close": "close_{o}",
    "slice": "slice_{o}",
    "heat": "Heat_{o}_by_{t}",
    "boil": "Boil_{o}_by_{t}",
    "toggle_on": "toggle_on_{o}",
    "toggle_off": "toggle_off_{o}",
}
ALLOWED_FORMS = ", ".join(f.replace("{o}", "<Obj>").replace("{t}", "<Rec>") for f in _FORMATS.values())
MAX_NAME = 120
_PREPOSITION = {"put": ("on", "in"), "heat": ("by",), "boil": ("by",)}


class SubTask(Frozen):
    """One sub-task: a verb applied to an object type, maybe with a target receptacle."""

    verb: Verb
    obj: str = Field(pattern=r"^[A-Z][A-Za-z]*$")
    target: str | None = Field(None, pattern=r"^[A-Z][A-Za-z]*$")
    index: int | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _arity(self) -> SubTask:
        needs_target = "{t}" in _FORMATS[self.verb]
        if needs_target and self.target is None:
            raise ValueError(f"verb {self.verb!r} needs a target receptacle")
        if not needs_target and self.target is not None:
            raise ValueError(f"verb {self.verb!r} takes no target")
        return self

    @property
    def id(self) -> str:
        """The canonical name, e.g. `put_Tomato_in_Bowl`, `open_Microwave_2`."""
        base = _FORMATS[self.verb].format(o=self.obj, t=self.target)
        return base if self.index is None else f"{base}_{self.index}"

    @property
    def base_id(self) -> str:
        """The name without its repeat suffix."""
        return self.replace(index=None).id if self.index is not None else self.id

    def objects(self) -> tuple[str, ...]:
        """The object types this sub-task touches."""
        return (self.obj,) if self.target is None else (self.obj, self.target)

    @classmethod
    def parse(cls, name: str) -> SubTask:
        """Parse a sub-task name; errors name the task, the bad part and what is allowed."""
        if not isinstance(name, str) or not name.strip():
            shown = repr(name)[:60]
            raise TaskError(
                f"a sub-task name must be a non-empty string, not {shown}; forms: {ALLOWED_FORMS}"
            )
        if len(name) > MAX_NAME:
            raise TaskError(f"sub-task name {name[:40]!r}… is longer than {MAX_NAME} characters")
        parts = name.strip().split("_")
        index: int | None = None
        if len(parts) > 1 and parts[-1].isdigit():
            index = int(parts.pop())
        verb = parts[0].lower()
        rest = parts[1:]
        if verb == "toggle" and rest and rest[0].lower() in ("on", "off"):
            verb = f"toggle_{rest.pop(0).lower()}"
        if verb == "pick" and rest and rest[0].lower() == "up":
            verb = "pickup"
            rest.pop(0)
        known = {"pickup", "put", "open", "close", "slice", "heat", "boil", "toggle_on", "toggle_off"}
        if verb not in known:
            raise TaskError(f"sub-task {name!r}: unknown verb {parts[0]!r}; allowed forms: {ALLOWED_FORMS}")
        target: str | None = None
        if verb in _PREPOSITION:
            if len(rest) != 3 or rest[1].lower() not in _PREPOSITION[verb]:
                preps = "/".join(_PREPOSITION[verb])
                raise TaskError(
                    f"sub-task {name!r}: {verb} needs the form {verb}_<Obj>_{preps}_<Rec>; "
                    f"allowed forms: {ALLOWED_FORMS}"
                )
            obj, prep, target = rest
            if verb == "put":
                verb = f"put_{prep.lower()}"
        else:
            if len(rest) != 1:
                raise TaskError(
                    f"sub-task {name!r}: {verb} takes exactly one object "
                    f"({_FORMATS[verb].format(o='<Obj>', t='')}); allowed forms: {ALLOWED_FORMS}"
                )
            obj = rest[0]
        for part in (obj, target):
            if part is not None and not (part[:1].isupper() and part.isalpha()):
                from heron.data_tables import data_table  # only when a name is wrong

                types = {t.lower(): t for t in data_table("object_types.json")["types"]}
                words = name.split("_")
                fixed = "_".join(types.get(w.lower(), w) if w in (obj, target) else w for w in words)
                hint = f"; did you mean {fixed!r}?" if part.lower() in types else ""
                raise TaskError(
                    f"sub-task {name!r}: {part!r} is not an AI2-THOR object type "
                    f"(CamelCase letters, e.g. Tomato, StoveBurner){hint}"
                )
        if target is not None and obj == target:
            how = {"put_in": "put in", "put_on": "put on"}.get(verb, "heated by")
            raise TaskError(
                f"sub-task {name!r}: the {obj} cannot be {how} itself; name another "
                f"{'receptacle' if verb.startswith('put') else 'appliance'}"
            )
        return cls(verb=verb, obj=obj, target=target, index=index)

    def check_in_scene(self, scene: Scene) -> None:
        """Every object type this sub-task names must exist in the scene."""
        for type_name in self.objects():
            if not scene.has_type(type_name):
                raise TaskError(
                    f"sub-task {self.id!r}: unknown object {type_name!r} in scene "
                    f"{scene.name}; scene has: {closest_names(type_name, scene.types(), limit=100)}"
                )


Relation = Literal[
    "sliced", "cooked", "in", "on", "not_in", "not_on", "open", "closed", "switched_on", "switched_off",
    "filled",
]  # fmt: skip
_UNARY = ("sliced", "cooked", "open", "closed")


class Condition(Frozen):
    """One condition on the final world state, in the world's vocabulary.

    Written `Tomato sliced`, `Egg cooked`, `Fridge closed`, `Toaster switched off`,
    `Apple in Bowl`, `Apple not in Bowl`, `Mug filled with Coffee`.
    """

    obj: str
    relation: Relation
    target: str | None = None

    @classmethod
    def parse(cls, text: str) -> Condition:
        words = text.split()
        if len(words) == 2 and words[1] in _UNARY:
            return cls(obj=words[0], relation=words[1])
        if len(words) == 3 and words[1] == "switched" and words[2] in ("on", "off"):
            return cls(obj=words[0], relation=f"switched_{words[2]}")
        if len(words) == 3 and words[1] in ("in", "on"):
            return cls(obj=words[0], relation=words[1], target=words[2])
        if len(words) == 4 and words[1] == "not" and words[2] in ("in", "on"):
            return cls(obj=words[0], relation=f"not_{words[2]}", target=words[3])
        if len(words) == 4 and words[1:3] == ["filled", "with"]:
            return cls(obj=words[0], relation="filled", target=words[3])
        raise TaskError(
            f"goal condition {text!r} is not one of: 'X sliced', 'X cooked', 'X open', 'X closed', "
            "'X switched on', 'X switched off', 'X in/on Y', 'X not in/on Y', 'X filled with Y'"
        )

    def __str__(self) -> str:
        rel = "filled with" if self.relation == "filled" else self.relation.replace("_", " ")
        return f"{self.obj} {rel}" + (f" {self.target}" if self.target else "")


def _type_words(type_name: str) -> str:
    """'EggCracked' -> 'egg cracked' (a type name as people write it)."""
    return re.sub(r"(?<!^)(?=[A-Z])", " ", type_name).lower()


class GoalSpec(Frozen):
    """What the task graph is for: a conjunction of conditions on the final world state.

    `dish` names it ("salad", "coffee and toast", or the utterance of a direct command);
    `dishes` are the recipes asked for, `items` their chosen ingredients, `commands` the
    conditions that direct commands asked for ("put the apple in the fridge"), kept
    when the goal is changed; `quantities` the counts people said ("two apples"): the
    world tracks one object per type, so they are reported, not multiplied. `order`: the
    parts in the order the person said them ("a salad, then a coffee"), each a name and
    its conditions; every step of a later part waits for the earlier part's last steps
    (`heron.decompose.planner.in_order`). Empty when no order was said ("and").
    """

    dish: str
    utterance: str = ""
    items: tuple[str, ...] = ()
    excluded: tuple[str, ...] = ()
    conditions: tuple[Condition, ...] = ()
    dishes: tuple[str, ...] = ()
    commands: tuple[Condition, ...] = ()
    quantities: tuple[tuple[str, int], ...] = ()
    order: tuple[tuple[str, tuple[Condition, ...]], ...] = ()

    def words(self) -> str:
        """The goal in one line for people ("make salad and coffee with lettuce, tomato,
        without apple"): what a changed goal now asks for, which no single utterance says."""
        if not self.dishes:
            return self.dish
        parts = ["make " + " and ".join(self.dishes)]
        if self.items:
            parts[0] += " with " + ", ".join(map(_type_words, self.items))
        if self.excluded:
            parts.append("without " + ", ".join(map(_type_words, self.excluded)))
        parts += [str(c) for c in self.commands]
        return ", ".join(parts)


class TaskGraph(Frozen):
    """Sub-tasks and dependencies `(a, b)`: a must finish before b starts."""

    tasks: tuple[SubTask, ...]
    deps: tuple[tuple[str, str], ...] = ()
    goal: GoalSpec | None = None

    @model_validator(mode="after")
    def _valid(self) -> TaskGraph:
        if len(self.tasks) > (most := limit("max_tasks")):
            raise GraphError(
                f"the task graph has {len(self.tasks)} sub-tasks, over the limit of {most}; "
                f"raise {env_name('max_tasks')} if it is right"
            )
        ids = [t.id for t in self.tasks]
        seen = set(ids)
        dup = first_duplicate(ids)
        if dup is not None:
            raise GraphError(f"sub-task {dup!r} appears twice; add a suffix (_1, _2) to repeated actions")
        for a, b in self.deps:
            for end in (a, b):
                if end not in seen:
                    raise GraphError(
                        f"dependency [{a!r}, {b!r}] names unknown sub-task {end!r}; "
                        f"known: {closest_names(end, ids)}"
                    )
            if a == b:
                raise GraphError(f"dependency [{a!r}, {b!r}]: a sub-task cannot depend on itself")
        cycle = find_cycle(ids, self.deps)
        if cycle:
            raise GraphError(
                "dependencies form a cycle: "
                + " -> ".join([*cycle, cycle[0]])
                + "; remove one of these edges"
            )
        return self

    @classmethod
    def from_names(cls, tasks: list[str], deps: list[list[str]] | list[tuple[str, str]]) -> TaskGraph:
        """Build from names as in the paper's decomposition output; names are normalised."""
        if len(tasks) > (most := limit("max_tasks")):
            raise GraphError(
                f"the task graph has {len(tasks)} sub-tasks, over the limit of {most}; "
                f"raise {env_name('max_tasks')} if it is right"
            )
        parsed = [SubTask.parse(t) for t in tasks]
        canon = {t: p.id for t, p in zip(tasks, parsed, strict=True)}
        canon.update({p.id: p.id for p in parsed})
        lowered = {k.lower(): v for k, v in canon.items()}
        norm_deps = []
        for pair in deps:
            if (
                not isinstance(pair, list | tuple)
                or len(pair) != 2
                or not all(isinstance(x, str) for x in pair)
            ):
                raise GraphError(f"dependency {str(pair)[:80]} must be a pair of names [before, after]")
            norm_deps.append(tuple(canon.get(x, lowered.get(str(x).lower(), str(x))) for x in pair))
        return cls(tasks=tuple(parsed), deps=tuple(dict.fromkeys(norm_deps)))

    @classmethod
    def from_paper_json(cls, data: object) -> TaskGraph:
        """Parse `{"tasks": [...], "dependencies": [[a, b], ...]}`; other keys are an error."""
        if not isinstance(data, dict):
            raise GraphError('a task graph must be a JSON object {"tasks": [...], "dependencies": [...]}')
        extra = set(data) - {"tasks", "dependencies"}
        if extra:
            raise GraphError(f"unknown key {sorted(extra)[0]!r} in task graph; allowed: tasks, dependencies")
        tasks = data.get("tasks")
        if not isinstance(tasks, list) or not tasks:
            raise GraphError("task graph needs a non-empty list 'tasks'")
        deps = data.get("dependencies", [])
        if not isinstance(deps, list):
            raise GraphError("'dependencies' must be a list of [before, after] pairs")
        return cls.from_names(tasks, deps)

    def to_paper_json(self) -> dict[str, list[Any]]:
        """`{"tasks", "dependencies"}`: the decomposition format of the paper."""
        return {"tasks": [t.id for t in self.tasks], "dependencies": [list(d) for d in self.deps]}

    @cached_property
    def _by_id(self) -> dict[str, SubTask]:
        return {t.id: t for t in self.tasks}

    def get(self, task_id: str) -> SubTask:
        try:
            return self._by_id[task_id]
        except KeyError:
            raise GraphError(
                f"unknown sub-task {task_id!r}; known: {closest_names(task_id, list(self._by_id))}"
            ) from None

    def ids(self) -> list[str]:
        """The sub-task ids in order (unique: validated), from the cached index: a live
        session asks for them on every tick and read, and each id is formatted anew."""
        return list(self._by_id)

    def digraph(self) -> nx.DiGraph:
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(self.ids())
        g.add_edges_from(self.deps)
        return g

    def reduced(self) -> TaskGraph:
        """The same graph without dependencies implied by others (transitive reduction)."""
        import networkx as nx

        red = nx.transitive_reduction(self.digraph())
        keep = tuple(d for d in self.deps if red.has_edge(*d))
        return self if keep == self.deps else self.replace(deps=keep)

    def check_in_scene(self, scene: Scene) -> None:
        for task in self.tasks:
            task.check_in_scene(scene)

    def critical_path(self, durations: dict[str, float]) -> tuple[float, list[str]]:
        """Longest chain of dependent tasks under `durations` (seconds), and its tasks."""
        return critical_path(self.ids(), self.deps, durations)


def critical_path(
    nodes: list[str], edges: tuple[tuple[str, str], ...] | list[tuple[str, str]], durations: dict[str, float]
) -> tuple[float, list[str]]:
    """Longest path by node weight in a DAG: (length, nodes on it)."""
    g = Dag(nodes, edges)
    finish: dict[str, float] = {}
    best_pred: dict[str, str | None] = {}
    for n in g.topological_order():
        preds = list(g.predecessors(n))
        start = 0.0
        best_pred[n] = None
        for p in preds:
            if finish[p] > start:
                start, best_pred[n] = finish[p], p
        finish[n] = start + durations.get(n, 0.0)
    if not finish:
        return 0.0, []
    last = max(finish, key=finish.__getitem__)
    path = [last]
    while (pred := best_pred[path[-1]]) is not None:
        path.append(pred)
    return finish[last], path[::-1]
