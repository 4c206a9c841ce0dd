"""Kitchen scenes: objects with positions and AI2-THOR flags, and the reachable floor grid.

A scene file is the JSON of `heron/data/scenes/FloorPlanN.json` (real AI2-THOR 5
metadata). Objects are referred to by their AI2-THOR id (`Type|+x.xx|+y.yy|+z.zz`)
or, where the scene has exactly one, by type. Ids from older AI2-THOR releases (the
paper's) resolve to the same type's object nearest in position, within 0.1 m.
"""

from __future__ import annotations

import logging
import math
import re
from functools import cached_property
from importlib import resources
from pathlib import Path

from pydantic import ConfigDict, Field, ValidationError, model_validator

from heron.errors import SceneError, closest_names
from heron.io import format_validation_error, read_data_file
from heron.limits import limit
from heron.model import Frozen

log = logging.getLogger(__name__)

ALIAS_TOLERANCE_M = 0.1
_ID_RE = re.compile(r"^([A-Za-z]+)\|([+-]?\d+\.\d+)\|([+-]?\d+\.\d+)\|([+-]?\d+\.\d+)(?:\|.*)?$")


def check_coordinates(*values: float) -> None:
    """Positions are metres in a kitchen: finite (pydantic checks) and within the size limit."""
    most = limit("max_coordinate")
    for v in values:
        if abs(v) > most:
            raise ValueError(f"coordinate {v:g} m is beyond {most:g} m; positions are metres in one room")


class Vec3(Frozen):
    """A point in AI2-THOR's frame: y is up, the floor is the (x, z) plane."""

    x: float
    y: float = 0.0
    z: float

    @model_validator(mode="after")
    def _on_earth(self) -> Vec3:
        check_coordinates(self.x, self.y, self.z)
        return self

    def floor_distance(self, other: Vec3 | tuple[float, float]) -> float:
        """Distance on the floor plane (x, z)."""
        ox, oz = (other.x, other.z) if isinstance(other, Vec3) else other
        return math.hypot(self.x - ox, self.z - oz)


class GridPoint(Frozen):
    """A reachable agent position on the scene's 0.25 m floor grid."""

    x: float
    z: float

    @model_validator(mode="after")
    def _on_earth(self) -> GridPoint:
        check_coordinates(self.x, self.z)
        return self


class SceneObject(Frozen):
    """One object of the scene with the AI2-THOR flags HERON reasons about."""

    id: str
    type: str
    position: Vec3
    pickupable: bool = False
    receptacle: bool = False
    openable: bool = False
    sliceable: bool = False
    toggleable: bool = False
    cookable: bool = False
    parent_receptacles: tuple[str, ...] = ()

    def flags(self) -> list[str]:
        """The names of the flags that are true, for listings."""
        names = ("pickupable", "receptacle", "openable", "sliceable", "toggleable", "cookable")
        return [n for n in names if getattr(self, n)]


class Scene(Frozen):
    """A kitchen: its objects, the agents' start pose, and the reachable floor grid."""

    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True, allow_inf_nan=False)

    name: str = Field(alias="scene")
    source: str = ""
    agent_start: Vec3
    objects: tuple[SceneObject, ...]
    reachable_positions: tuple[GridPoint, ...] = ()

    @model_validator(mode="after")
    def _unique_ids(self) -> Scene:
        seen: set[str] = set()
        for obj in self.objects:
            if obj.id in seen:
                raise ValueError(f"object id {obj.id!r} appears twice; ids must be unique")
            seen.add(obj.id)
        if not self.objects:
            raise ValueError("the scene has no objects")
        for obj in self.objects:
            for parent in obj.parent_receptacles:
                if parent not in seen:
                    raise ValueError(
                        f"object {obj.id!r} lists parent_receptacles {parent!r}, which is no object of "
                        f"the scene; closest ids: {closest_names(parent, sorted(seen))}"
                    )
        return self

    def unknown_types(self, label: str | None = None) -> list[str]:
        """A note per object type that is not an AI2-THOR type (`data/object_types.json`),
        with the closest ones: a typo ("Letuce") would otherwise just be a new type that no
        goal finds. A scene may bring types of its own, so this warns and does not refuse."""
        import difflib

        from heron.data_tables import data_table

        known = list(data_table("object_types.json")["types"])
        notes = []
        for t in self.types():
            if t in known:
                continue
            close = difflib.get_close_matches(t, known, n=3, cutoff=0.6)
            hint = f"did you mean {' or '.join(close)}?" if close else "no AI2-THOR type is close"
            notes.append(
                f"scene {label or self.name}: object type {t!r} ({self.of_type(t)[0].id}) is not an "
                f"AI2-THOR type; {hint} (kept as a type of this scene: fix the spelling if it is a typo)"
            )
        return notes

    @cached_property
    def _by_id(self) -> dict[str, SceneObject]:
        return {o.id: o for o in self.objects}

    @cached_property
    def _by_type(self) -> dict[str, tuple[SceneObject, ...]]:
        out: dict[str, list[SceneObject]] = {}
        for o in self.objects:
            out.setdefault(o.type, []).append(o)
        return {t: tuple(v) for t, v in out.items()}

    def types(self) -> list[str]:
        """Object types present, sorted."""
        return sorted(self._by_type)

    def has_type(self, type_name: str) -> bool:
        return type_name in self._by_type

    def of_type(self, type_name: str) -> tuple[SceneObject, ...]:
        """All objects of a type; an unknown type is an error listing what the scene has."""
        found = self._by_type.get(type_name)
        if not found:
            raise SceneError(
                f"unknown object {type_name!r} in scene {self.name}; scene has: "
                f"{closest_names(type_name, self.types(), limit=100)}"
            )
        return found

    def get(self, ref: str) -> SceneObject:
        """Resolve an object id (current or older AI2-THOR) or a type with one instance."""
        if ref in self._by_id:
            return self._by_id[ref]
        match = _ID_RE.match(ref)
        if match is None:
            candidates = self.of_type(ref)
            if len(candidates) > 1:
                ids = ", ".join(o.id for o in candidates)
                raise SceneError(
                    f"object type {ref!r} is ambiguous in scene {self.name} "
                    f"({len(candidates)} objects); name one by id: {ids}"
                )
            return candidates[0]
        type_name = match.group(1)
        x, y, z = (float(match.group(i)) for i in (2, 3, 4))
        candidates = self.of_type(type_name)
        best = min(
            candidates,
            key=lambda o: math.dist((o.position.x, o.position.y, o.position.z), (x, y, z)),
        )
        dist = math.dist((best.position.x, best.position.y, best.position.z), (x, y, z))
        if dist > ALIAS_TOLERANCE_M:
            ids = ", ".join(o.id for o in candidates)
            raise SceneError(
                f"object {ref!r} is not in scene {self.name}: the nearest {type_name} is "
                f"{dist:.2f} m away (limit {ALIAS_TOLERANCE_M} m); scene has: {ids}"
            )
        return best


def relabel(scene: Scene, proxies: dict[str, str], name: str | None = None) -> Scene:
    """A copy where objects of type `old` become type `new` (benchmark proxies, paper App. B.1).

    Ids keep their position part (`Bread|-00.52|...` -> `Chicken|-00.52|...`), and
    containers' references follow.
    """
    renamed: dict[str, str] = {}
    for obj in scene.objects:
        if obj.type in proxies:
            renamed[obj.id] = proxies[obj.type] + obj.id[len(obj.type) :]
    for old in proxies:
        if not scene.has_type(old):
            raise SceneError(f"cannot relabel {old!r}: scene {scene.name} has none")
    objects = tuple(
        o.replace(
            id=renamed.get(o.id, o.id),
            type=proxies.get(o.type, o.type),
            parent_receptacles=tuple(renamed.get(p, p) for p in o.parent_receptacles),
        )
        for o in scene.objects
    )
    return scene.replace(objects=objects, name=name or scene.name)


def bundled_scene_names() -> list[str]:
    """Names of the kitchens shipped with HERON, in numeric order."""
    folder = resources.files("heron.data") / "scenes"
    names = [p.name[: -len(".json")] for p in folder.iterdir() if p.name.endswith(".json")]
    return sorted(names, key=lambda n: (len(n), n))


def load_scene(name_or_path: str | Path, notes: list[str] | None = None) -> Scene:
    """Load a bundled scene by name (`FloorPlan1`) or a scene JSON file by path.

    A file's object types that AI2-THOR does not have (`Scene.unknown_types`) are
    warned about, or added to `notes` when given (a plan's notes, which `--json` shows)."""
    text = str(name_or_path)
    if text in bundled_scene_names():
        data = read_data_file(Path(str(resources.files("heron.data") / "scenes" / f"{text}.json")))
        label = text
    elif text.endswith((".json", ".yaml", ".yml")) or Path(text).exists():
        scene = scene_from_data(read_data_file(text), text)
        unknown = scene.unknown_types(text)
        if notes is not None:
            notes.extend(unknown)
        else:
            for note in unknown:
                log.warning("warning: %s", note)
        return scene
    else:
        raise SceneError(
            f"unknown scene {text!r}; use a bundled name ("
            f"{closest_names(text, bundled_scene_names(), limit=6)}) or a path to a scene JSON"
        )
    return scene_from_data(data, label)


def scene_from_data(data: object, label: str) -> Scene:
    """Validate parsed scene JSON; every error names `label` and the offending field."""
    if not isinstance(data, dict):
        raise SceneError(f"{label}: a scene must be a JSON object")
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        raise SceneError(format_validation_error(exc, f"invalid scene {label}")) from None
