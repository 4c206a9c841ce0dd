"""Grounding phi(task) = (start location, end location) of each sub-task in a scene.

Locations are scene object ids. Fetched things are gathered at the *work area*, a
CounterTop (by default the one nearest the centre of the reachable floor). A
sub-task's own duration covers the moving between its start and end location;
moving between tasks is travel, which the scheduler minimises.
"""

from __future__ import annotations

from heron.errors import SceneError
from heron.model import Frozen
from heron.scene import Scene, SceneObject
from heron.tasks import SubTask, TaskGraph

WORK_AREA_TYPE = "CounterTop"


class Grounding(Frozen):
    """Where a sub-task starts and ends, and which scene objects it acts on."""

    start: str
    end: str
    obj: str
    target: str | None = None


def default_work_area(scene: Scene) -> SceneObject:
    """The CounterTop nearest the centre of the reachable floor (or the agents' start)."""
    counters = scene.of_type(WORK_AREA_TYPE) if scene.has_type(WORK_AREA_TYPE) else ()
    if not counters:
        raise SceneError(
            f"scene {scene.name} has no {WORK_AREA_TYPE} to gather things on; pass a work area id"
        )
    if scene.reachable_positions:
        n = len(scene.reachable_positions)
        cx = sum(p.x for p in scene.reachable_positions) / n
        cz = sum(p.z for p in scene.reachable_positions) / n
    else:
        cx, cz = scene.agent_start.x, scene.agent_start.z
    return min(counters, key=lambda o: (o.position.floor_distance((cx, cz)), o.id))


def work_area_object(scene: Scene, work_area: str | None) -> SceneObject:
    """The work area a user named (an open surface things can be put on), else the default.

    A receptacle one opens (a Fridge), carries (a Bowl) or switches on (a Microwave) is not
    a place to gather and cut at, nor is the Floor: each is refused with the scene's options.
    """
    if work_area is None:
        return default_work_area(scene)
    if not work_area.strip():  # an empty --work-area is a mistake, not "use the default"
        raise SceneError(f"the work area (--work-area) {work_area!r} is empty; {_surfaces(scene)}")
    try:
        obj = scene.get(work_area)
    except SceneError as exc:
        known = str(exc).split("; scene has")[0]
        raise SceneError(f"work area {work_area!r}: {known}; {_surfaces(scene)}") from None
    why = (
        "it is not a receptacle" if not obj.receptacle
        else "it opens" if obj.openable
        else "it is carried" if obj.pickupable
        else "it is switched on and off" if obj.toggleable
        else "it is the floor" if obj.type == "Floor"
        else None
    )
    if why is not None:
        raise SceneError(
            f"work area {work_area!r} ({obj.type}) is not a surface to gather things on: {why}; "
            f"{_surfaces(scene)}"
        )
    return obj


def _surfaces(scene: Scene) -> str:
    """The advice for a bad work area: the scene's counter tops, or the default."""
    surfaces = sorted(o.id for o in scene.objects if o.type == WORK_AREA_TYPE)
    return (
        f"give a {WORK_AREA_TYPE} id (scene {scene.name} has: {', '.join(surfaces[:6]) or 'none'}"
        f"{', …' if len(surfaces) > 6 else ''}) or leave --work-area out for the one nearest the middle"
    )


def _one_to_open(
    scene: Scene, type_name: str, holders: list[SceneObject], fetched: dict[str, SceneObject]
) -> None:
    """A graph opens each container type once (the world keeps one open/closed state per
    type): if what it fetches is in two closed containers of that type, one would stay
    shut (FloorPlan29's pot and bowl in two cabinets). Say so rather than ground it."""
    ids = {o.id for o in holders if o.id not in _initially_open(scene)}
    if len(ids) > 1:
        held = sorted(f for f, o in fetched.items() if ids & set(o.parent_receptacles))
        raise SceneError(
            f"the {' and the '.join(held)} are in {len(ids)} different closed {type_name}s "
            f"({', '.join(sorted(ids))}) in scene {scene.name}; HERON keeps one state per "
            f"{type_name} (one object per type) and would open only one: choose another kitchen"
        )


def _initially_open(scene: Scene) -> set[str]:
    from heron.data_tables import data_table
    from heron.standins import base_scene_name

    states = data_table("scene_states.json")["scenes"].get(base_scene_name(scene.name), {})
    return set(states.get("initially_open", []))


def _enclosed(scene: Scene, obj: SceneObject) -> bool:
    return any(scene.get(p).openable for p in obj.parent_receptacles if _known(scene, p))


def _known(scene: Scene, ref: str) -> bool:
    try:
        scene.get(ref)
    except SceneError:
        return False
    return True


def choose_instance(scene: Scene, type_name: str, wa: SceneObject) -> SceneObject:
    """The object of a type a task uses: the only one, else the one not shut away nearest the work area."""
    if type_name == WORK_AREA_TYPE:
        return wa
    options = scene.of_type(type_name)
    if len(options) == 1:
        return options[0]
    return min(options, key=lambda o: (_enclosed(scene, o), o.position.floor_distance(wa.position), o.id))


def ground_graph(graph: TaskGraph, scene: Scene, work_area: str | None = None) -> dict[str, Grounding]:
    """phi for every sub-task of the graph, binding each object type to one scene object."""
    graph.check_in_scene(scene)
    wa = work_area_object(scene, work_area)

    def near_wa(o: SceneObject) -> float:
        return o.position.floor_distance(wa.position)

    fetched = {t.obj for t in graph.tasks if t.verb == "pickup"}
    bound: dict[str, SceneObject] = {}
    for type_name in sorted({name for t in graph.tasks for name in t.objects()}):
        bound[type_name] = choose_instance(scene, type_name, wa)
    # A container that is opened holds what the graph fetches from it (the drawer with the knife).
    for type_name in sorted({t.obj for t in graph.tasks if t.verb in ("open", "close")}):
        holders = {p for f in fetched for p in bound[f].parent_receptacles}
        inside = [o for o in scene.of_type(type_name) if o.id in holders]
        _one_to_open(scene, type_name, inside, {f: bound[f] for f in fetched})
        if inside:
            bound[type_name] = min(inside, key=lambda o: (near_wa(o), o.id))
    # Different things put on the same kind of fixture get different instances (two burners).
    placement: dict[tuple[str, str], SceneObject] = {}
    for kind in {t.target for t in graph.tasks if t.verb in ("put_on", "put_in") and t.target}:
        if kind in fetched or kind == WORK_AREA_TYPE:
            continue
        items = sorted({t.obj for t in graph.tasks if t.target == kind and t.verb in ("put_on", "put_in")})
        options = sorted(scene.of_type(kind), key=lambda o: (near_wa(o), o.id))
        for i, item in enumerate(items):
            placement[(item, kind)] = options[i % len(options)]

    def where(type_name: str) -> str:
        """Where an object is when a task starts: the work area once fetched."""
        return wa.id if type_name in fetched else bound[type_name].id

    out: dict[str, Grounding] = {}
    for task in graph.tasks:
        obj = bound[task.obj].id
        target = bound[task.target].id if task.target else None
        start = end = where(task.obj)
        if task.verb == "pickup":
            start, end = obj, wa.id
        elif task.verb in ("put_in", "put_on"):
            assert task.target is not None
            if task.target in fetched or task.target == WORK_AREA_TYPE:
                target = wa.id if task.target == WORK_AREA_TYPE else target
                end = wa.id
            else:
                target = placement[(task.obj, task.target)].id
                end = target
        elif task.verb in ("open", "close", "toggle_on", "toggle_off"):
            start = end = obj
        elif task.verb in ("heat", "boil"):
            assert task.target is not None
            start = end = _cooking_place(graph, task, bound, placement, wa, fetched)
            if task.target not in fetched:
                target = start
        out[task.id] = Grounding(start=start, end=end, obj=obj, target=target)
    return out


def _cooking_place(
    graph: TaskGraph,
    task: SubTask,
    bound: dict[str, SceneObject],
    placement: dict[tuple[str, str], SceneObject],
    wa: SceneObject,
    fetched: set[str],
) -> str:
    """Heat/Boil happen at the receptacle; a fetched pot is wherever it was put."""
    assert task.target is not None
    if (task.obj, task.target) in placement:
        return placement[(task.obj, task.target)].id
    if task.target not in fetched:
        return bound[task.target].id
    for other in graph.tasks:
        if other.verb == "put_on" and other.obj == task.target and other.target:
            if (other.obj, other.target) in placement:
                return placement[(other.obj, other.target)].id
            return bound[other.target].id
    return wa.id
