"""The frozen pydantic base every HERON data model derives from."""

from __future__ import annotations

from typing import Any, Literal, Self

from pydantic import BaseModel, ConfigDict

#: The two kinds of agent (`heron.agents` describes them; here so the Problem model,
#: which `heron solve` imports, does without the agent profiles).
AgentKind = Literal["human", "robot"]


def first_duplicate(ids: list[str]) -> str | None:
    """The first id that occurs twice, or None."""
    seen: set[str] = set()
    for i in ids:
        if i in seen:
            return i
        seen.add(i)
    return None


class Frozen(BaseModel):
    """Immutable, validated, no extra keys, finite numbers only. `replace()` returns a validated copy."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def replace(self, **changes: Any) -> Self:
        """Return a copy with `changes` applied, validated like a new object."""
        data = {name: getattr(self, name) for name in type(self).model_fields}
        data.update(changes)
        return type(self).model_validate(data)
