"""One look per controller, the same in every figure.

:data:`CONTROLLER_STYLES` gives each registered controller
(:data:`hhc.controllers.registry.CONTROLLERS`) its own colour and line style, so ``hhc-rls`` is
the same orange dash-dot line in the vibration, deflection, harmonic and convergence
figures.  Colours are matplotlib's
``tab10`` entries, each used once; controllers whose lines coincide while no limit is reached
(``hhc``, ``hhc-clipped``, ``allocation``) differ in dash pattern as well, so the line drawn
last does not hide the others.  The open-loop baseline is always a thin dark dashed line.
A controller registered later (a user controller) gets a colour from the unused ones, chosen
by its name, and a dash-dot-dot line: still the same in every figure.

:data:`ACTUATOR_STYLES` does the same for the actuator sets (marker and colour), used where
the sets share one axes (sweeps).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

__all__ = [
    "ACTUATOR_STYLES",
    "BASELINE_STYLE",
    "CONTROLLER_STYLES",
    "LineStyle",
    "actuator_style",
    "controller_style",
]


@dataclass(frozen=True)
class LineStyle:
    """How one series is drawn.

    Parameters
    ----------
    color : str
        Matplotlib colour.
    linestyle : str or tuple
        Matplotlib line style (``'-'``, ``'--'`` or an ``(offset, (on, off, ...))`` dash).
    label : str
        Legend text.
    marker : str, optional
        Marker for points (sweeps, per-update values).
    linewidth : float, optional
        Line width [pt].
    """

    color: str
    linestyle: str | tuple
    label: str
    marker: str = "o"
    linewidth: float = 1.5

    def line(self, *, marker: bool = False) -> dict:
        """Keyword arguments of ``Axes.plot`` for this style.

        Parameters
        ----------
        marker : bool, optional
            Include the marker (default: lines only).

        Returns
        -------
        dict
        """
        kw = {
            "color": self.color,
            "linestyle": self.linestyle,
            "linewidth": self.linewidth,
        }
        if marker:
            kw |= {"marker": self.marker, "markersize": 4}
        return kw


#: dash patterns beyond matplotlib's four named styles
_LONG_DASH = (0, (7, 2.5))
_DASH_DOT_DOT = (0, (5, 1.5, 1, 1.5, 1, 1.5))
_DOTTED = (0, (1, 1.2))

#: registry name -> style (one tab10 colour each; the greys are kept for the baseline)
CONTROLLER_STYLES: dict[str, LineStyle] = {
    "none": LineStyle("tab:gray", "-", "none (open loop)", "x"),
    "open-loop": LineStyle("tab:purple", _DOTTED, "open-loop", "v"),
    "hhc": LineStyle("tab:blue", "-", "hhc", "o"),
    "hhc-clipped": LineStyle("tab:cyan", _LONG_DASH, "hhc-clipped", "s"),
    "hhc-rls": LineStyle("tab:orange", "-.", "hhc-rls", "^"),
    "hhc-kalman": LineStyle("tab:brown", _DASH_DOT_DOT, "hhc-kalman", "D"),
    "allocation": LineStyle("tab:green", (0, (2.5, 1.5)), "allocation", "P", 1.8),
    "lqg": LineStyle("tab:red", "-", "lqg", "*"),
}
#: the open-loop steady state every closed loop is measured against
BASELINE_STYLE = LineStyle("0.2", "--", "open loop (baseline)", "_", 1.0)
#: colours left for controllers registered after these (tab10 minus the ones above)
_SPARE_COLORS = ("tab:pink", "tab:olive")

#: actuator set (``[actuators] use``) -> style
ACTUATOR_STYLES: dict[str, LineStyle] = {
    "swashplate": LineStyle("tab:blue", "-", "swashplate (root pitch)", "o"),
    "servoflap": LineStyle("tab:orange", "--", "servoflap", "s"),
    "both": LineStyle("tab:green", "-.", "both", "^"),
}


def controller_style(name: str) -> LineStyle:
    """The style of a controller, by registry name.

    Parameters
    ----------
    name : str
        Controller name (``'hhc-rls'``); an unregistered name gets a stable style of its own
        (a spare colour chosen by a hash of the name, dash-dot-dot).

    Returns
    -------
    LineStyle
    """
    style = CONTROLLER_STYLES.get(name)
    if style is not None:
        return style
    color = _SPARE_COLORS[zlib.crc32(name.encode()) % len(_SPARE_COLORS)]
    return LineStyle(color, _DASH_DOT_DOT, name, "h")


def actuator_style(name: str) -> LineStyle:
    """The style of an actuator set (``'swashplate'``, ``'servoflap'``, ``'both'``).

    Parameters
    ----------
    name : str
        Actuator set; another name gets a grey solid line.

    Returns
    -------
    LineStyle
    """
    return ACTUATOR_STYLES.get(name, LineStyle("tab:gray", "-", name, "h"))
