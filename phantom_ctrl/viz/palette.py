"""The project's colours: one colour per signal or method, in every 2D and 3D picture.

A signal (the truth, the end-effector path, the desired path, the obstacle, the contact
force) or a method (an observer, a network, an identified model) is drawn in the same colour
in every matplotlib figure and in the Meshcat replay, and no colour stands for two things.
Variants of one method (levels of the model error, test sets, pushes) are drawn in shades
of its colour or with other line styles, never in another method's colour.
"""

from __future__ import annotations

__all__ = ["PALETTE", "color", "meshcat_color", "shades", "method_key", "STYLE_CYCLE"]

PALETTE: dict[str, str] = {
    # signals
    "truth": "#000000",  # true τ_ext, τ_dist, F (what an estimate is scored against)
    "actual": "#1f77b4",  # the end effector: its path and its marker
    "desired": "#2ca02c",  # the desired path and the desired point
    "obstacle": "#d62728",  # virtual fixtures / walls
    "force": "#9c27b0",  # the contact force on the robot
    "robot": "#a9a9a9",  # the robot's links in the 3D replay (neutral)
    # observers alone (the lumped estimate); the NDOB is the paper's baseline
    "ndob": "#7f7f7f",
    "gmo": "#bcbd22",
    "eso": "#17becf",
    "eso_position": "#0b6e79",
    "dkf": "#d6a100",
    "smo": "#393b79",
    # the observer on an identified model (learning from logs)
    "identified": "#6b3fa0",
    # learned internal models: the separated estimate τ̂_ext = τ̂ − NN
    "fnn": "#ff7f0e",
    "cnn": "#8c564b",
    "narx": "#e377c2",
    "fnn_std": "#b35806",  # the fNN's estimate under a std-scaled threshold
    "fnn_holds": "#7f2704",  # the fNN trained on trajectories and set-point holds
}

_ALIASES = {
    "observer": "ndob",  # the observer alone (collision detection, learn stage "urdf")
    "urdf": "ndob",
    "separated": "fnn",
    "std_scaled": "fnn_std",
    "identified+network": "fnn",
    "urdf+network": "fnn",
    "fnn_traj": "fnn",
    "fnn_both": "fnn_holds",
}

#: Line styles for variants drawn in one colour (levels, test sets, pushes).
STYLE_CYCLE = ("-", "--", "-.", ":")


def method_key(name: str) -> str:
    """The palette key of a signal, method, stage or detector name (case-insensitive).

    Raises:
        KeyError: If the name has no colour (listing the known names).
    """
    key = name.strip().lower().replace(" ", "_")
    key = _ALIASES.get(key, key)
    if key not in PALETTE:
        raise KeyError(f"no colour for {name!r}; known: {sorted(PALETTE) + sorted(_ALIASES)}")
    return key


def color(name: str) -> str:
    """The colour of a signal or method as ``#rrggbb`` (see :data:`PALETTE`)."""
    return PALETTE[method_key(name)]


def meshcat_color(name: str) -> int:
    """The colour of a signal or method as the integer 0xRRGGBB Meshcat takes."""
    return int(color(name)[1:], 16)


def _mix(hex_color: str, other: float, share: float) -> str:
    """``hex_color`` mixed with grey level ``other`` (0 black, 1 white) by ``share``."""
    rgb = [int(hex_color[i:i + 2], 16) / 255.0 for i in (1, 3, 5)]
    out = [(1.0 - share) * c + share * other for c in rgb]
    return "#" + "".join(f"{round(255 * c):02x}" for c in out)


def shades(name: str, n: int) -> list[str]:
    """``n`` shades of one colour, light to dark (levels of one method).

    The lightest is the colour mixed 55 % with white, the darkest 40 % with black; one shade
    is the colour itself.
    """
    base = color(name)
    if n <= 1:
        return [base]
    out = []
    for k in range(n):
        s = -0.55 + 0.95 * k / (n - 1)  # -0.55 (light) … +0.40 (dark)
        out.append(_mix(base, 1.0, -s) if s < 0 else _mix(base, 0.0, s))
    return out
