"""Component registries: a config model and a factory per name, from which configs are derived.

A trajectory or disturbance module declares its config section (a pydantic model whose
``type`` field is a one-value ``Literal``, the component's name) beside its class, and
registers the factory that builds the component from it::

    class FigureEightCfg(Strict):
        type: Literal["figure_eight"]
        R: float = Field(0.02, gt=0)

    @TRAJECTORIES.register(FigureEightCfg)
    def _figure_eight(cfg, robot, q_start, duration): ...

The config schema (:class:`~phantom_ctrl.sim.config.SimConfig`'s discriminated unions) and
the builder (:mod:`phantom_ctrl.sim.build_sources`) are derived from the registries: adding a
component is one module plus its tests. Controllers register the same way
(:data:`CONTROLLERS`, a section without ``type`` being the impedance controller). Observers
have their own registry by name
(:mod:`phantom_ctrl.observers.base`), their gains being free ``params``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Union, get_args

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

__all__ = ["Strict", "Vec3", "Gain", "Registry", "TRAJECTORIES", "DISTURBANCES", "CONTROLLERS",
           "SENSORS",
           "compiled_owner"]

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Gain = float | list[float]


class Strict(BaseModel):
    """A config section: unknown keys, NaN and inf are errors; values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Registry:
    """Name → (config model, factory) for one kind of component.

    Args:
        kind: What the components are (``trajectory``, ``disturbance``), for error messages.
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, tuple[type[Strict], Callable[..., Any]]] = {}

    @staticmethod
    def name_of(config: type[Strict]) -> str:
        """The component name: the one value of the config's ``type: Literal[...]`` field."""
        field = config.model_fields.get("type")
        args = get_args(field.annotation) if field is not None else ()
        if len(args) != 1 or not isinstance(args[0], str):
            raise TypeError(f"{config.__name__} needs a field `type: Literal['<name>']`")
        return args[0]

    def register(self, config: type[Strict]) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """Decorator registering ``factory`` for ``config`` under the config's type name."""

        def deco(factory: Callable[..., Any]) -> Callable[..., Any]:
            name = self.name_of(config)
            if name in self._entries and self._entries[name][0] is not config:
                raise ValueError(f"{self.kind} {name!r} is registered twice")
            self._entries[name] = (config, factory)
            return factory

        return deco

    def names(self) -> tuple[str, ...]:
        """Registered names, in registration order."""
        return tuple(self._entries)

    def config_union(self, default: str | None = None) -> Any:
        """The discriminated union of every registered config model (by ``type``).

        With ``default``, a section without ``type`` is that component's (so a config that
        never named its controller keeps loading).
        """
        models = tuple(config for config, _ in self._entries.values())
        if len(models) == 1:
            return models[0]
        if default is None:
            return Annotated[Union[models], Field(discriminator="type")]  # noqa: UP007

        def pick(value: Any) -> Any:
            if isinstance(value, dict):
                return value.get("type", default)
            return getattr(value, "type", default)

        tagged = tuple(Annotated[config, Tag(name)] for name, (config, _) in self._entries.items())
        message = f"unknown {self.kind} type; available: {', '.join(self._entries)}"
        return Annotated[Union[tagged], Discriminator(  # noqa: UP007
            pick, custom_error_type="unknown_type", custom_error_message=message)]

    def build(self, cfg: Strict, *args: Any, **kwargs: Any) -> Any:
        """Call the factory registered for ``cfg``'s type."""
        return self._entries[cfg.type][1](cfg, *args, **kwargs)  # type: ignore[attr-defined]


TRAJECTORIES = Registry("trajectory")
DISTURBANCES = Registry("disturbance")
CONTROLLERS = Registry("controller")
#: Sensor models (``sensors.type``; the contract: :mod:`phantom_ctrl.sensors`).
SENSORS = Registry("sensors")


def compiled_owner(obj: Any, compiled: str, python: tuple[str, ...]) -> type | None:
    """The class whose member ``compiled`` is ``obj``'s compiled form, or None.

    The one rule of every component's compiled contract (observers' ``compiled_update``,
    disturbances' ``lowered``, compensators' ``compiled_source``): the first class of ``obj``'s
    MRO that defines ``compiled``, provided ``obj``'s class uses that class's ``python``
    members (the Python form the compiled one was written for). A subclass that overrides one
    of them without a compiled form of its own runs its Python on the NumPy engine.
    """
    cls = type(obj)
    for owner in cls.__mro__:
        if compiled in vars(owner):
            same = all(getattr(cls, name, None) is getattr(owner, name, None) for name in python)
            return owner if same else None
    return None
