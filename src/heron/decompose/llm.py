"""The LLM decomposer: the paper's task-decomposition role, with every answer checked.

The prompt (`data/prompts/decompose.txt`) follows the structure of the paper's
Appendix D in our own words; the answer keeps its format `{"tasks",
"dependencies"}`, so recorded answers of any model replay. Checks: allowed verbs
only, objects present in the scene, known dependency ends, no cycle, redundant
dependencies removed. On a violation the model is asked once more with the exact
errors; if that fails too, the embedded recipes take over when they know the dish,
otherwise the error says what went wrong.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from string import Template

from heron.decompose.recipes import DecompositionError, RecipeDecomposer, parse_goal
from heron.errors import HeronError
from heron.limits import env_name, limit
from heron.llm import ChatClient, LLMClient, ask_with_repair
from heron.scene import Scene
from heron.tasks import ALLOWED_FORMS, Condition, GoalSpec, SubTask, TaskGraph

SCHEMA = {
    "type": "object",
    "properties": {
        "tasks": {"type": "array", "items": {"type": "string"}},
        "dependencies": {"type": "array", "items": {"type": "array", "items": {"type": "string"}}},
        "goal": {"type": "array", "items": {"type": "string"}},
    },
    "required": ["tasks", "dependencies"],
}


def prompt_template(name: str) -> Template:
    return Template((resources.files("heron.data") / "prompts" / name).read_text(encoding="utf-8"))


def scene_json(scene: Scene) -> str:
    """The scene as the prompts show it: ids, types, positions (cm precision), flags."""
    rows = [
        {
            "id": o.id,
            "type": o.type,
            "position": [round(o.position.x, 2), round(o.position.y, 2), round(o.position.z, 2)],
            "properties": o.flags(),
            "in": list(o.parent_receptacles),
        }
        for o in scene.objects
        if o.type not in ("Floor", "Window", "LightSwitch")
    ]
    return json.dumps({"scene": scene.name, "objects": rows}, separators=(",", ":"))


def check_decomposition(answer: object, scene: Scene) -> tuple[TaskGraph | None, list[str]]:  # noqa: C901
    """Parse an answer into a reduced graph, or list every problem found in it.

    An answer `{"goal": ["Egg cooked", ...]}` gives conditions instead: HERON plans them.
    """
    if isinstance(answer, dict) and "goal" in answer and "tasks" not in answer:
        return _goal_answer(answer, scene)
    errors: list[str] = []
    if not isinstance(answer, dict) or not isinstance(answer.get("tasks"), list) or not answer["tasks"]:
        return None, [
            'the answer must be a JSON object with a non-empty list "tasks" and a list "dependencies"'
        ]
    if len(answer["tasks"]) > (most := limit("max_llm_tasks")):
        return None, [
            f"the answer lists {len(answer['tasks'])} sub-tasks, over the limit of {most} for one goal "
            f"(raise {env_name('max_llm_tasks')} if a goal really needs more)"
        ]
    deps_given = answer.get("dependencies", [])
    if isinstance(deps_given, list) and len(deps_given) > 20 * most:
        return None, [f"the answer lists {len(deps_given)} dependencies, over the limit of {20 * most}"]
    extra = set(answer) - {"tasks", "dependencies"}
    if extra:
        errors.append(f"unknown keys {sorted(extra)}; only tasks and dependencies are allowed")
    parsed: dict[str, SubTask] = {}
    for name in answer["tasks"]:
        try:
            task = SubTask.parse(str(name))
            task.check_in_scene(scene)
        except HeronError as exc:
            errors.append(str(exc).split("; allowed forms")[0].split("; scene has")[0])
            continue
        parsed[str(name)] = task
    deps = answer.get("dependencies", [])
    if not isinstance(deps, list):
        errors.append('"dependencies" must be a list of [before, after] pairs')
        deps = []
    if errors:
        return None, errors
    try:
        graph = TaskGraph.from_names(list(parsed), deps)
    except HeronError as exc:
        return None, [str(exc)]
    problem = _execution_problem(graph, scene)
    return (None, [problem]) if problem else (graph.reduced(), [])


def _goal_answer(answer: dict, scene: Scene) -> tuple[TaskGraph | None, list[str]]:
    """Goal conditions from the model, planned by HERON's planner (and so executable)."""
    from heron.decompose.planner import plan_goal

    items = answer.get("goal")
    if not isinstance(items, list) or not items or set(answer) - {"goal"}:
        return None, ['"goal" must be the only key and a non-empty list of conditions']
    errors: list[str] = []
    conditions: list[Condition] = []
    for text in items:
        try:
            conditions.append(Condition.parse(str(text)))
        except HeronError as exc:
            errors.append(str(exc))
    if errors:
        return None, errors
    try:
        graph = plan_goal(GoalSpec(dish="", conditions=tuple(conditions)), scene)
    except HeronError as exc:
        return None, [str(exc)]
    return graph, []


def _execution_problem(graph: TaskGraph, scene: Scene) -> str | None:
    """Why the graph cannot run in the symbolic world (in a dependency order), or None."""
    from heron.decompose.planner import execute
    from heron.world import StepFailed, World

    try:
        execute(graph, World.initial(scene))
    except StepFailed as exc:
        return f"executing the graph in the kitchen fails: {exc}"
    return None


def _said_order(graph: TaskGraph, utterance: str, scene: Scene, current: GoalSpec | None) -> TaskGraph:
    """The LLM's graph with the order the person said ("a salad, then a coffee"), as the
    embedded decomposer orders its own: read by the goal language when it can read the
    utterance (`planner.in_order`); otherwise the model's own order stands."""
    from heron.decompose.planner import in_order
    from heron.world import World

    try:
        said = parse_goal(utterance, current)
    except DecompositionError:
        return graph
    if not said.order or graph.goal is None:
        return graph
    goal = graph.goal.replace(order=said.order)
    return in_order(graph, goal, World.initial(scene)).replace(goal=goal)


def goal_from_graph(utterance: str, graph: TaskGraph) -> GoalSpec:
    """Final-state conditions implied by an LLM graph's last steps."""
    conditions: list[Condition] = []
    for t in graph.tasks:
        if t.verb == "slice":
            conditions.append(Condition(obj=t.obj, relation="sliced"))
        elif t.verb in ("put_in", "put_on"):
            relation = "in" if t.verb == "put_in" else "on"
            conditions.append(Condition(obj=t.obj, relation=relation, target=t.target))
        elif t.verb in ("heat", "boil"):
            conditions.append(Condition(obj=t.obj, relation="cooked"))
    items = tuple(dict.fromkeys(t.obj for t in graph.tasks if t.verb == "pickup"))
    return GoalSpec(dish=utterance, utterance=utterance, items=items, conditions=tuple(conditions))


@dataclass
class LLMDecomposer:
    """Decompose with an LLM; `client` defaults to one built from the environment."""

    model: str
    client: ChatClient | None = None
    notes: list[str] = field(default_factory=list)

    def decompose(self, utterance: str, scene: Scene, current: GoalSpec | None = None) -> TaskGraph:
        client = self.client or LLMClient(model=self.model)
        state = ""
        if current is not None:
            state = f"\nWHAT WAS ASKED BEFORE: {current.utterance!r}; plan the new goal in full.\n"
        prompt = prompt_template("decompose.txt").substitute(
            scene=scene_json(scene), allowed=ALLOWED_FORMS, goal=utterance, state=state
        )
        graph, problems, first = ask_with_repair(
            client, prompt, SCHEMA, "task_graph", lambda answer: check_decomposition(answer, scene)
        )
        if graph is not None:
            if first:
                self.notes.append(f"LLM decomposition repaired after: {'; '.join(first)}")
            if graph.goal is not None:  # the model gave conditions
                graph = graph.replace(goal=graph.goal.replace(dish=utterance, utterance=utterance))
            else:
                graph = graph.replace(goal=goal_from_graph(utterance, graph))
            return _said_order(graph, utterance, scene, current)
        return self._fallback(utterance, scene, current, problems)

    def _fallback(
        self, utterance: str, scene: Scene, current: GoalSpec | None, problems: list[str]
    ) -> TaskGraph:
        why = "; ".join(problems)
        try:
            parse_goal(utterance, current)
        except DecompositionError:
            raise DecompositionError(
                f"the LLM ({self.model}) gave no usable task graph for {utterance!r}: {why}; and HERON "
                "has no recipe for it. Try another model, or add a recipe in heron/data/recipes/"
            ) from None
        # Said once, by whoever shows the notes (the CLI prints them; bench logs them).
        self.notes.append(f"LLM decomposition unusable ({why}); using the embedded recipe instead")
        return RecipeDecomposer().decompose(utterance, scene, current=current)
