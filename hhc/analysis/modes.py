"""Text views of the blade modes (``hhc modes``, ``hhc model-tour``)."""

from __future__ import annotations

from hhc.analysis.thrust import rotor_line

__all__ = ["modes_table"]


def modes_table(modes, rotor_summary: dict) -> str:
    """The readable modes table: frequency per rev, kind, label and node positions.

    Parameters
    ----------
    modes : hhc.models.BladeModes
        The blade modes.
    rotor_summary : dict
        ``RotorProperties.summary()``.

    Returns
    -------
    str
    """
    n_el = modes.fe.mesh.n_elements
    lines = [
        rotor_line(rotor_summary),
        f"rotating in-vacuo blade modes ({modes.n_modes} modes, {n_el} finite elements)",
        f"{'#':>3}  {'freq [/rev]':>11}  {'kind':<10}  {'mode':<10}  nodes r/R",
    ]
    for row in modes.table():
        nodes = ", ".join(f"{r:.3f}" for r in row["nodes_r"]) or "-"
        lines.append(
            f"{row['index']:>3}  {row['frequency_per_rev']:>11.4f}  {row['kind']:<10}  "
            f"{row['label']:<10}  {nodes}"
        )
    return "\n".join(lines)
