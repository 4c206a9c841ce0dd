"""Registries for HERON's pluggable roles: a name maps to a lazily imported factory.

Built-in entries are `"module:attr"` strings, imported only when asked for (so listing
or choosing a solver does not import OR-Tools or scipy). Plug-ins call `register()`
with a factory or a `"module:attr"` string, or declare a Python entry point in the
role's group (e.g. `heron.schedulers`). Built-ins are always present: registering a
plug-in never hides them, and a plug-in cannot silently replace one.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

from heron.errors import HeronError, closest_names

T = TypeVar("T")


class RegistryError(HeronError):
    """A name is not registered, or its implementation cannot be loaded or built."""


@dataclass(frozen=True)
class Entry:
    """How to build one implementation: a factory (or its `"module:attr"` path) and fixed options.

    `extra` names the optional dependency group it needs (`pip install 'heron-hrc[extra]'`);
    `reproducible` are the options that make it give the same answer for the same input
    whatever the machine's load (the Session asks for them so that replay is exact).
    """

    target: str | Callable[..., Any]
    options: Mapping[str, Any] = field(default_factory=dict)
    extra: str | None = None
    reproducible: Mapping[str, Any] = field(default_factory=dict)


class Registry(Generic[T]):
    """Name -> implementation of one role (`noun` names it in messages: 'solver', 'estimator')."""

    def __init__(
        self,
        noun: str,
        builtins: Mapping[str, Entry | str],
        group: str | None = None,
        error: type[HeronError] = RegistryError,
    ) -> None:
        self.noun = noun
        self.group = group
        self.error = error
        self._builtin = {name: _entry(e) for name, e in builtins.items()}
        self._plugins: dict[str, Entry] = {}
        self._entry_points_loaded = False

    # ---------------------------------------------------------------- registering
    def register(
        self,
        name: str,
        target: str | Callable[..., T],
        *,
        extra: str | None = None,
        reproducible: Mapping[str, Any] | None = None,
        replace: bool = False,
        **options: Any,
    ) -> None:
        """Make an implementation available as `name` (`options` are passed to its factory)."""
        if not name or not isinstance(name, str):
            raise self.error(f"a {self.noun} name must be a non-empty string, got {name!r}")
        if name in self._builtin:
            raise self.error(f"{self.noun} {name!r} is built in; register yours under another name")
        if name in self._plugins and not replace:
            raise self.error(f"{self.noun} {name!r} is already registered; pass replace=True to replace it")
        if isinstance(target, str):
            _split(target, self.error)
        elif not callable(target):
            raise self.error(f"{self.noun} {name!r}: the factory must be callable or 'module:attr'")
        self._plugins[name] = Entry(target, dict(options), extra, dict(reproducible or {}))

    def unregister(self, name: str) -> None:
        """Remove a plug-in (built-ins stay)."""
        if name not in self._plugins:
            raise self.error(f"{self.noun} {name!r} is not a registered plug-in")
        del self._plugins[name]

    # ---------------------------------------------------------------- looking up
    def names(self) -> list[str]:
        """Every available name: built-ins first, then plug-ins in registration order."""
        self._load_entry_points()
        return [*self._builtin, *self._plugins]

    def __contains__(self, name: object) -> bool:
        return name in self._builtin or name in self._plugins

    def entry(self, name: str) -> Entry:
        """The entry of `name`; a clear error (with the closest names) if there is none."""
        if name not in self:
            self._load_entry_points()
        found = self._builtin.get(name) or self._plugins.get(name)
        if found is None:
            raise self.error(f"unknown {self.noun} {name!r}; available: {closest_names(name, self.names())}")
        return found

    def factory(self, name: str) -> Callable[..., T]:
        """The factory of `name`, imported now; a clear error if its extra is missing."""
        entry = self.entry(name)
        if not isinstance(entry.target, str):
            return entry.target
        module, attr = _split(entry.target, self.error)
        try:
            found = getattr(importlib.import_module(module), attr)
        except ModuleNotFoundError as exc:
            raise self._missing(name, entry, exc) from None
        except ImportError as exc:  # a name the module imports from another is not there
            raise self.error(f"{self.noun} {name!r} cannot be imported: {exc}") from None
        except AttributeError:
            raise self.error(f"{self.noun} {name!r}: {module!r} has no attribute {attr!r}") from None
        return found  # type: ignore[no-any-return]

    def create(self, name: str, *, reproducible: bool = False, **options: Any) -> T:
        """Build `name` with its registered options, then the reproducible ones, then `options`."""
        entry = self.entry(name)
        factory = self.factory(name)
        merged = {**entry.options, **(entry.reproducible if reproducible else {}), **options}
        what = f"{self.noun} {name!r}"
        if not callable(factory):
            kind = type(factory).__name__
            raise self.error(f"{what} names a {kind}, which cannot be built; give module:Class (a class)")
        _check_options(factory, merged, what, self.error)
        try:
            return factory(**merged)
        except ModuleNotFoundError as exc:  # imported when built (a bridge importing rclpy)
            raise self._missing(name, entry, exc) from None
        except ImportError as exc:
            raise self.error(f"{what} cannot be built: {exc}") from None
        except TypeError as exc:
            if _binds(factory, merged):  # the arguments fit: the error is the factory's own
                raise
            given = ", ".join(sorted(merged)) or "no arguments"
            raise self.error(
                f"{what} cannot be built with {given}: {exc}; HERON builds it with those alone, so give "
                "its other settings defaults (or read them from the environment or a file)"
            ) from None

    def _missing(self, name: str, entry: Entry, exc: ModuleNotFoundError) -> HeronError:
        """The one-line error for a module `name` needs and this Python lacks, with how to get it
        (heron/data/missing_modules.yaml, else the entry's extra: ROS 2's rclpy is no pip extra)."""
        from heron.data_tables import data_table  # yaml: only on this error, never on the solve path

        top = (exc.name or "a module").split(".")[0]  # the package to get: rclpy for rclpy.action
        own = isinstance(entry.target, str) and (entry.target.split(":")[0] + ".").startswith(top + ".")
        hints: dict[str, str] = data_table("missing_modules.yaml")["modules"]
        if top in hints:
            hint = hints[top]
        elif entry.extra:
            hint = f"install the extra: pip install 'heron-hrc[{entry.extra}]'"
        elif own:
            hint = "check the name, or put the folder that holds it on PYTHONPATH"
        else:
            hint = "install the package that provides it"
        return self.error(f"{self.noun} {name!r} needs {top!r}, which is not installed; {hint}")

    def _load_entry_points(self) -> None:
        """Add the plug-ins that installed packages declare in this role's entry-point group."""
        if self._entry_points_loaded or self.group is None:
            return
        self._entry_points_loaded = True
        for ep in entry_points(group=self.group):
            if ep.name not in self:
                self._plugins[ep.name] = Entry(ep.value)


def _entry(value: Entry | str) -> Entry:
    return value if isinstance(value, Entry) else Entry(value)


def _split(path: str, error: type[HeronError]) -> tuple[str, str]:
    module, sep, attr = path.partition(":")
    if not sep or not module or not attr:
        raise error(f"{path!r} is not of the form 'package.module:attribute'")
    return module, attr


def _binds(factory: Callable[..., Any], options: Mapping[str, Any]) -> bool:
    """Do `options` fit the factory's signature (True when it has none to check)?"""
    try:
        inspect.signature(factory).bind(**options)
    except TypeError:
        return False
    except ValueError:  # no signature
        return True
    return True


def _check_options(
    factory: Callable[..., Any], options: Mapping[str, Any], what: str, error: type[HeronError]
) -> None:
    """Refuse an option the factory does not take, naming the ones it does (no silent drop)."""
    if not options:  # nothing to refuse (and inspect.signature costs ~0.3 ms a call)
        return
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):  # a builtin without a signature: let the call decide
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    accepted = [n for n, p in params.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    unknown = [k for k in options if k not in accepted]
    if unknown:
        raise error(
            f"{what} does not take option {unknown[0]!r}; it takes: {', '.join(accepted) or 'no options'}"
        )
