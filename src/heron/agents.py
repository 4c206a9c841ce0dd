"""Agent specifications: who can move how fast, reach how far, and act how quickly.

The paper's robot is a Clearpath Husky base with a UR3 arm; its numbers are the
defaults below. Humans get their own spec (walking kinematics, hand times per verb).
Users describe their own team in a JSON/YAML file (`load_team`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from heron.data_tables import data_table
from heron.errors import AgentSpecError
from heron.io import format_validation_error, read_data_file
from heron.limits import env_name, limit
from heron.model import AgentKind, Frozen


class BaseSpec(Frozen):
    """Mobile-base (or walking) kinematics."""

    max_linear_velocity: float = Field(1.0, gt=0, description="m/s")
    linear_acceleration: float = Field(0.5, gt=0, description="m/s^2")
    max_angular_velocity: float = Field(120.0, gt=0, description="deg/s")
    navigation_overhead: float = Field(1.0, ge=0, description="s, perception and planning")


#: A person's walking: a kitchen pace, quick turns, little to plan.
HUMAN_BASE = BaseSpec(
    max_linear_velocity=1.2, linear_acceleration=1.0, max_angular_velocity=180.0, navigation_overhead=0.5
)


class ArmSpec(Frozen):
    """Manipulator and how its reach is checked.

    Reach: the base stands at the reachable grid point nearest the object; the arm
    is mounted `mount_forward` metres ahead of the base centre (towards the object) at
    `mount_height`. `reach_check` "horizontal" compares the floor-plane distance from
    the mount to the object with `max_reach`; "spherical" uses the 3-D distance.
    """

    max_reach: float = Field(0.8, gt=0, description="m")
    gripper_open_time: float = Field(0.7, ge=0, description="s")
    gripper_close_time: float = Field(0.7, ge=0, description="s")
    manipulation_overhead: float = Field(2.0, ge=0, description="s, perception and fine-tuning")
    end_effector_speed: float = Field(0.25, gt=0, description="m/s, average")
    fine_tuning_time: float = Field(1.25, ge=0, description="s")
    mount_height: float = Field(0.5, ge=0, description="m above the floor")
    mount_forward: float = Field(0.0, ge=0, description="m ahead of the base centre")
    reach_check: Literal["horizontal", "spherical", "none"] = "horizontal"


class AgentSpec(Frozen):
    """One agent of the team."""

    id: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    kind: AgentKind
    base: BaseSpec = BaseSpec()
    arm: ArmSpec | None = None
    hand_times: dict[str, float] = Field(
        default_factory=dict,
        description="human only: seconds per verb, overriding the data table",
    )
    payload_kg: float | None = Field(None, gt=0)

    @model_validator(mode="before")
    @classmethod
    def _kind_defaults(cls, data: Any) -> Any:
        """Unset parts take the kind's: a person walks at a person's pace (not the robot
        base's), a robot given no `arm` has the paper's UR3."""
        if isinstance(data, dict) and data.get("kind") == "human" and "base" not in data:
            return {**data, "base": HUMAN_BASE}
        if isinstance(data, dict) and data.get("kind") == "robot" and "arm" not in data:
            return {**data, "arm": ArmSpec()}
        return data

    @model_validator(mode="after")
    def _kind_fits(self) -> AgentSpec:
        if self.kind == "robot" and self.arm is None:
            raise ValueError(
                f"robot {self.id!r} needs an arm: leave 'arm' out (or give {{}}) for the paper's UR3, "
                "or give its figures (max_reach, ...)"
            )
        if self.kind == "human" and self.arm is not None:
            raise ValueError(f"person {self.id!r} has an 'arm' spec, which only a robot uses; remove it")
        if self.kind == "robot" and self.hand_times:
            raise ValueError(f"robot {self.id!r} has hand_times, which only a person uses; remove them")
        phases = data_table("physics.yaml")["human_phases"]
        for phase, seconds in self.hand_times.items():
            if phase not in phases:
                raise ValueError(
                    f"agent {self.id!r}: no hand phase {phase!r}; hand_times takes: {', '.join(phases)}"
                )
            if seconds < 0:
                raise ValueError(f"agent {self.id!r}: hand time of {phase!r} is negative ({seconds})")
        return self


def default_robot(agent_id: str = "robot") -> AgentSpec:
    """The paper's robot: Husky base (1.0 m/s, 0.5 m/s^2, 120 deg/s) with a UR3 arm."""
    return AgentSpec(id=agent_id, kind="robot", base=BaseSpec(), arm=ArmSpec())


def default_human(agent_id: str = "human") -> AgentSpec:
    """A person walking at a kitchen pace (`HUMAN_BASE`); hand times from `data/physics.yaml`."""
    return AgentSpec(id=agent_id, kind="human")


class Team(Frozen):
    """The agents that share the work; ids are unique."""

    agents: tuple[AgentSpec, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique(self) -> Team:
        if len(self.agents) > (most := limit("max_agents")):
            raise ValueError(
                f"the team has {len(self.agents)} agents, over the limit of {most}; "
                f"raise {env_name('max_agents')} if it is right"
            )
        ids = [a.id for a in self.agents]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"agent id {sorted(dup)[0]!r} appears twice; ids must be unique")
        return self

    def get(self, agent_id: str) -> AgentSpec:
        for agent in self.agents:
            if agent.id == agent_id:
                return agent
        raise AgentSpecError(f"unknown agent {agent_id!r}; team has: {', '.join(a.id for a in self.agents)}")


def default_team() -> Team:
    """One human and the paper's robot."""
    return Team(agents=(default_human(), default_robot()))


def load_team(path: str | Path) -> Team:
    """Read a team file: `{"agents": [{"id": ..., "kind": "robot", "arm": {...}}, ...]}`."""
    data = read_data_file(path)
    if isinstance(data, list):
        data = {"agents": data}
    if not isinstance(data, dict):
        raise AgentSpecError(f'{path}: a team file must hold an object {{"agents": [...]}} or a list')
    try:
        return Team.model_validate(data)
    except ValidationError as exc:
        raise AgentSpecError(format_validation_error(exc, f"invalid team file {path}")) from None
