"""The observation layout of FormationEnv, declared once.

One agent's observation is a concatenation of named :class:`Block` s (:data:`LAYOUT`). A block
is ``count`` slots of the same :class:`Field` s; ``count`` is 1, or K (neighbour slots) or k
(obstacle slots) of the scenario, and a field's width may be T, the number of vehicle types
of the one-hot (:func:`vehicle_types`: the five of ``Formation-v0`` plus any other model the
team uses). Each field says which sensing scale divides it (``pos``, ``vel``, ``age`` of
the scenario's ``sensing`` section, or none) and in which frame it is (the agent's own yaw
frame, its body frame, or frame-free).

Everything else is generated from the declaration: :func:`obs_dim`, the scale vector
(:func:`observation_scale`), the index of every block (:func:`observation_slices`,
:func:`split_observation`) and the tables of docs/env.md (:func:`markdown_table`) and of
``FormationEnv``'s docstring (:func:`rst_table`). ``core.observe`` computes the blocks by name
and concatenates them in this order.
"""

from __future__ import annotations

import functools
import textwrap
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from auv_marl.dynamics import MODELS

V0_TYPES = ("kinematic_auv", "double_integrator_auv", "auv5", "auv5_full", "usv3")
"""The one-hot columns every scenario has: the vehicle types of ``Formation-v0``.

Fixed, so that registering a new model changes no existing scenario's observation; a model
outside this list gets a column only in scenarios whose team uses it (:func:`vehicle_types`).
"""


def vehicle_types(team_models: Iterable[str]) -> tuple[str, ...]:
    """The one-hot columns of a team using the models named ``team_models``.

    :data:`V0_TYPES`, then every other registered model the team uses, in registry order.
    """
    used = set(team_models)
    return V0_TYPES + tuple(name for name in MODELS if name in used and name not in V0_TYPES)


SCALES = ("pos", "vel", "age")
"""Sensing scales a field can be divided by (``SensingSpec.position_scale`` etc.)."""

FRAMES = ("yaw", "body", "none")
"""``yaw``: world vector rotated by −ψ_i into the agent's yaw frame; ``body``: body-frame (or
model-order) components of the agent's own motion; ``none``: frame-free."""

COUNTS = ("one", "neighbor_slots", "obstacle_slots")
"""How many slots a block has: 1, K neighbour slots, or k obstacle slots."""


class LayoutDims(NamedTuple):
    """The sizes that fix a scenario's observation layout."""

    n_types: int  # T: entries of the vehicle-type one-hot
    n_neighbor_slots: int  # K
    n_obstacle_slots: int  # k (sensing.k_obstacles)


@dataclass(frozen=True)
class Field:
    """A run of components of one slot of a block.

    Attributes:
        name: Field name, unique within its block.
        width: Number of components, or ``"types"`` for T (one per vehicle type).
        scale: Divisor, one of :data:`SCALES`, or None (flags, one-hot, sin and cos).
        frame: One of :data:`FRAMES`.
        doc: What the components are.

    """

    name: str
    width: int | str
    scale: str | None
    frame: str
    doc: str

    def __post_init__(self) -> None:
        if not (self.width == "types" or (isinstance(self.width, int) and self.width > 0)):
            raise ValueError(f"field {self.name!r}: width must be > 0 or 'types'")
        if self.scale is not None and self.scale not in SCALES:
            raise ValueError(f"field {self.name!r}: unknown scale {self.scale!r}")
        if self.frame not in FRAMES:
            raise ValueError(f"field {self.name!r}: unknown frame {self.frame!r}")

    def size(self, dims: LayoutDims) -> int:
        """Number of components for ``dims``."""
        return dims.n_types if self.width == "types" else int(self.width)


@dataclass(frozen=True)
class Block:
    """A named part of the observation: ``count`` slots of ``fields``.

    Attributes:
        name: Block name (the key of :func:`observation_slices`).
        fields: The fields of one slot, in order.
        count: One of :data:`COUNTS`.
        doc: What the block is, for the docs table (fields are appended).

    """

    name: str
    fields: tuple[Field, ...]
    count: str = "one"
    doc: str = ""

    def __post_init__(self) -> None:
        if self.count not in COUNTS:
            raise ValueError(f"block {self.name!r}: unknown count {self.count!r}")
        names = [f.name for f in self.fields]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"block {self.name!r}: needs fields with distinct names")

    def slots(self, dims: LayoutDims) -> int:
        """Number of slots for ``dims``."""
        if self.count == "neighbor_slots":
            return dims.n_neighbor_slots
        if self.count == "obstacle_slots":
            return dims.n_obstacle_slots
        return 1

    def slot_size(self, dims: LayoutDims) -> int:
        """Components of one slot."""
        return sum(f.size(dims) for f in self.fields)

    def size(self, dims: LayoutDims) -> int:
        """Components of the whole block."""
        return self.slots(dims) * self.slot_size(dims)


LAYOUT: tuple[Block, ...] = (
    Block(
        "vehicle_type",
        (Field("one_hot", "types", None, "none", "vehicle type one-hot, order "
               "`" + ", ".join(V0_TYPES) + "`, then any other model the team uses "
               "(`env.vehicle_types`)"),),
    ),
    Block(
        "formation_error",
        (Field("error", 3, "pos", "yaw", "formation error `p_i − (p̂_L + δ_i(t))` from the "
               "*leader estimate*; z component 0 for surface vessels; all 0 while the leader "
               "is unknown"),),
    ),
    Block(
        "heading_error",
        (Field("sin_cos", 2, None, "none", "`sin`, `cos` of `wrap(ψ_i − ψ̂_L)`; (0, 1) while "
               "the leader is unknown"),),
    ),
    Block(
        "own_velocity",
        (Field("velocity", 5, "vel", "body", "own velocity part, model order, zero-padded to "
               "5: kinematic `[u, v, w, r]` (the inputs applied in the last step), double "
               "integrator `[ẋ, ẏ, ż, θ̇, ψ̇]` (relative to the water), auv5 `[u, v, w, q, r]`, "
               "usv3 `[u, v, r, 0, 0]`; angular rates use the same scale"),),
    ),
    Block(
        "leader_velocity",
        (Field("velocity", 3, "vel", "yaw", "leader velocity estimate"),),
    ),
    Block(
        "leader_known",
        (Field("flag", 1, None, "none", "leader estimate known (1) or not (0)"),),
    ),
    Block(
        "neighbors",
        (
            Field("position", 3, "pos", "yaw", "held position of the neighbour minus own "
                  "position"),
            Field("velocity", 3, "vel", "yaw", "the neighbour's world velocity from its "
                  "message, *not* relative"),
            Field("age", 1, "age", "none", "age of the held message [steps]"),
            Field("valid", 1, None, "none", "valid flag"),
        ),
        count="neighbor_slots",
        doc="neighbour slot `s = 0..K−1`",
    ),
    Block(
        "obstacles",
        (
            Field("vector", 3, "pos", "yaw", "vector from the vehicle to the closest surface "
                  "point; inside an obstacle it points to the nearest exit"),
            Field("distance", 1, "pos", "none", "signed distance (negative inside)"),
            Field("valid", 1, None, "none", "valid flag"),
        ),
        count="obstacle_slots",
        doc="obstacle slot `j = 0..k−1` (nearest first by signed distance, only those with "
            "signed distance ≤ `sensing.range`)",
    ),
    Block(
        "steps_since_transmit",
        (Field("steps", 1, "age", "none", "steps since own last transmission: 0 in the step "
               "the agent transmitted, 10⁶ before its first transmission (hence `clip` after "
               "scaling)"),),
    ),
)
"""The observation of every FormationEnv agent, in order."""

BLOCKS = {block.name: block for block in LAYOUT}


def dims_of(spec: Any) -> LayoutDims:
    """The :class:`LayoutDims` of a ``CoreSpec`` (or ``dims`` itself)."""
    if isinstance(spec, LayoutDims):
        return spec
    return spec.layout_dims


def obs_dim(spec: Any) -> int:
    """Length of one agent's observation for a ``CoreSpec`` or :class:`LayoutDims`."""
    dims = dims_of(spec)
    return sum(block.size(dims) for block in LAYOUT)


def observation_slices(spec: Any) -> dict[str, slice]:
    """Block name → its slice of the flat observation (for a ``CoreSpec`` or ``LayoutDims``).

    Example: ``obs[observation_slices(env.spec_core)["formation_error"]]``.
    """
    return dict(_slices(dims_of(spec)))


@functools.lru_cache(maxsize=64)
def _slices(dims: LayoutDims) -> tuple[tuple[str, slice], ...]:
    out, start = [], 0
    for block in LAYOUT:
        size = block.size(dims)
        out.append((block.name, slice(start, start + size)))
        start += size
    return tuple(out)


def split_observation(spec: Any, obs: Any) -> dict[str, dict[str, Any]]:
    """Split observations ``(..., obs_dim)`` into ``{block: {field: array}}``.

    Each field array has shape ``(..., slots, width)`` for slotted blocks (neighbours,
    obstacles) and ``(..., width)`` otherwise. Values are as observed (scaled and clipped).
    """
    dims = dims_of(spec)
    obs = np.asarray(obs)
    out = {}
    for name, where in _slices(dims):
        block = BLOCKS[name]
        part = obs[..., where].reshape(obs.shape[:-1] + (block.slots(dims), block.slot_size(dims)))
        fields, start = {}, 0
        for f in block.fields:
            value = part[..., start : start + f.size(dims)]
            fields[f.name] = value if block.count != "one" else value[..., 0, :]
            start += f.size(dims)
        out[name] = fields
    return out


@functools.lru_cache(maxsize=64)
def observation_scale(dims: LayoutDims, sensing: Any) -> np.ndarray:
    """(obs_dim,) read-only divisor of each component (1 for fields without a scale)."""
    values = {
        None: 1.0,
        "pos": sensing.position_scale,
        "vel": sensing.velocity_scale,
        "age": sensing.age_scale,
    }
    scale = []
    for block in LAYOUT:
        slot = [values[f.scale] for f in block.fields for _ in range(f.size(dims))]
        scale += slot * block.slots(dims)
    scale = np.asarray(scale, dtype=float)
    scale.flags.writeable = False
    return scale


# ---------------------------------------------------------------------- docs table
class _Offset(NamedTuple):
    """A start index ``const + per_k_neighbors·K + per_k_obstacles·k`` (T already in const)."""

    const: int
    per_k_neighbors: int
    per_k_obstacles: int

    def plus(self, other: _Offset) -> _Offset:
        return _Offset(*(a + b for a, b in zip(self, other)))

    def text(self, extra: str = "") -> str:
        terms = [str(self.const)] if self.const or not (self[1] or self[2] or extra) else []
        for coef, sym in ((self.per_k_neighbors, "K"), (self.per_k_obstacles, "k")):
            if coef:
                terms.append(f"{coef}{sym}" if coef != 1 else sym)
        if extra:
            terms.append(extra)
        return " + ".join(terms)


def _block_offset(block: Block, slot_size: int) -> _Offset:
    if block.count == "neighbor_slots":
        return _Offset(0, slot_size, 0)
    if block.count == "obstacle_slots":
        return _Offset(0, 0, slot_size)
    return _Offset(slot_size, 0, 0)


_SCALE_TEXT = {None: "–", "pos": "÷pos", "vel": "÷vel", "age": "÷age"}
_FRAME_TEXT = {"yaw": "own yaw frame", "body": "", "none": ""}


def _field_text(f: Field, size: int | None = None) -> str:
    notes = [str(size)] if size is not None and size > 1 else []
    notes += [_FRAME_TEXT[f.frame]] if _FRAME_TEXT[f.frame] else []
    return f"{f.doc} ({', '.join(notes)})" if notes else f.doc


def table_rows(n_types: int = len(V0_TYPES)) -> list[tuple[str, str, str]]:
    """``(indices, content, scale)`` of every block, generated from :data:`LAYOUT`.

    Indices are written for T = ``n_types`` vehicle types and symbolic K neighbour and k
    obstacle slots; slotted blocks give the indices of slot ``s`` (or ``j``).
    """
    dims = LayoutDims(n_types, 1, 1)
    rows = []
    start = _Offset(0, 0, 0)
    for i, block in enumerate(LAYOUT):
        width = block.slot_size(dims)
        if block.count == "one":
            end = start.plus(_Offset(width - 1, 0, 0))
            index = start.text() if width == 1 else f"{start.text()}–{end.text()}"
            if i == len(LAYOUT) - 1:
                index += " (last)"
            content = "; ".join(_field_text(f) for f in block.fields)
            scales = ", ".join(dict.fromkeys(_SCALE_TEXT[f.scale] for f in block.fields))
        else:
            slot = f"{width}{'s' if block.count == 'neighbor_slots' else 'j'}"
            index = f"{start.text(slot)} … {start.text(slot)} + {width - 1}"
            parts = [_field_text(f, f.size(dims)) for f in block.fields]
            content = f"{block.doc}: " + ", ".join(parts)
            scales = ", ".join(_SCALE_TEXT[f.scale] for f in block.fields)
        rows.append((index, content, scales))
        start = start.plus(_block_offset(block, width))
    return rows


def markdown_table(n_types: int = len(V0_TYPES)) -> str:
    """The observation table of docs/env.md (Markdown), see :func:`table_rows`."""
    lines = ["| indices | content | scale |", "| --- | --- | --- |"]
    lines += [f"| {index} | {content} | {scale} |" for index, content, scale in table_rows(n_types)]
    return "\n".join(lines)


def rst_table(n_types: int = len(V0_TYPES), content_width: int = 40) -> str:
    """The observation table of ``FormationEnv``'s docstring (reST simple table, wrapped)."""
    rows = table_rows(n_types)
    wide = [max(len(r[0]) for r in rows), content_width, max(len(r[2]) for r in rows)]
    rule = "  ".join("=" * w for w in wide)

    def line(cells: tuple[str, str, str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(cells, wide)).rstrip()

    lines = [rule, line(("indices", "meaning", "scale")), rule]
    for index, content, scale in rows:
        wrapped = textwrap.wrap(content, content_width) or [""]
        lines.append(line((index, wrapped[0], scale if len(wrapped) == 1 else "")))
        for k, part in enumerate(wrapped[1:], start=2):
            lines.append(line(("", part, scale if k == len(wrapped) else "")))
    lines.append(rule)
    return "\n".join(lines)


def obs_dim_formula(n_types: int = len(V0_TYPES)) -> str:
    """``obs_dim`` as a formula in K and k, e.g. ``19 + 8·K + 5·k + 1``."""
    dims = LayoutDims(n_types, 1, 1)
    terms, const = [], 0
    for block in LAYOUT:
        size = block.slot_size(dims)
        if block.count == "one":
            const += size
            continue
        if const:
            terms.append(str(const))
            const = 0
        terms.append(f"{size}·{'K' if block.count == 'neighbor_slots' else 'k'}")
    if const:
        terms.append(str(const))
    return " + ".join(terms)


__all__ = [
    "BLOCKS",
    "LAYOUT",
    "V0_TYPES",
    "Block",
    "Field",
    "LayoutDims",
    "markdown_table",
    "obs_dim",
    "obs_dim_formula",
    "observation_scale",
    "observation_slices",
    "rst_table",
    "split_observation",
    "table_rows",
    "vehicle_types",
]
