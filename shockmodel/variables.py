"""The one declaration of every variable the shock model produces.

Each entry gives the CF ``units`` and ``long_name``; writers and documentation
read them from here.  Heights and lengths are measured in the chute frame:
heights normal to the bed, lengths along it.
"""

from __future__ import annotations

VARIABLES: dict[str, tuple[str, str]] = {
    # the incoming flow
    "h1": ("m", "incoming flow thickness, normal to the bed"),
    "u1": ("m s-1", "incoming depth-averaged velocity, along the bed (downslope positive)"),
    "phi1": ("1", "incoming depth-averaged solid volume fraction"),
    "froude": ("1", "incoming Froude number u1 / sqrt(g h1 cos(slope))"),
    # the bore
    "h2": ("m", "bore (jump) height, normal to the bed"),
    "vn": ("m s-1", "bore velocity along the bed (negative: moving upslope)"),
    "force_jump": ("N", "force of the jump on the dead zone F_s"),
    # the dead zone and the wall
    "shock_distance": ("m", "distance L_s travelled by the bore from the wall"),
    "dead_zone_length": ("m", "dead-zone length l_dz (L_s capped by the released mass)"),
    "runup": ("m", "run-up h_dz of the dead zone against the wall"),
    "dead_zone_weight": ("N", "weight W_dz of the dead zone (capped at m_tot g)"),
    "force_wall": ("N", "total wall-normal force on the wall F"),
    "force_hydrostatic": ("N", "hydrostatic design force k/2 rho g cos(slope) h1^2 w"),
    "force_hydrodynamic": ("N", "hydrodynamic design force C_d rho u1^2 h1 w"),
}

#: Model parameters, recorded as coordinates of the model's datasets.
PARAMETERS: dict[str, tuple[str, str]] = {
    "phi_dz": ("1", "dead-zone (and bore) volume fraction phi_dz = phi2"),
    "mu_dz": ("1", "Coulomb friction coefficient of the dead zone on the bed"),
    "c_dz": ("1", "dead-zone shape coefficient: area / (l_dz h_dz), 1 rectangle, 1/2 triangle"),
    "h_plus": ("m", "run-up in excess of the bore height, h_dz - max(h2)"),
    "m_tot": ("kg", "released mass"),
    "slope_deg": ("degree", "chute inclination"),
    "rho_p": ("kg m-3", "particle density"),
    "width": ("m", "chute width"),
    "g": ("m s-2", "gravitational acceleration"),
    "k_hydrostatic": ("1", "coefficient k of the hydrostatic design formula"),
    "c_hydrodynamic": ("1", "coefficient C_d of the hydrodynamic design formula"),
}


def cf_attributes(table: dict[str, tuple[str, str]], name: str) -> dict[str, str]:
    """CF attributes (``units``, ``long_name``) of ``name`` in a declaration table.

    Parameters
    ----------
    table : dict
        Name -> (units, long name).
    name : str
        A key of ``table``.

    Returns
    -------
    dict
        ``{"units": ..., "long_name": ...}``.
    """
    units, long_name = table[name]
    return {"units": units, "long_name": long_name}


def attrs_of(name: str) -> dict[str, str]:
    """CF attributes of a shock-model variable or parameter (:data:`VARIABLES`, :data:`PARAMETERS`)."""
    return cf_attributes(VARIABLES if name in VARIABLES else PARAMETERS, name)
