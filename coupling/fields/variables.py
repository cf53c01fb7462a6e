"""The one declaration of every variable written to a case's fields file.

Heights and thicknesses are normal to the bed, positions and lengths along it;
"per area" means per unit bed area.
"""

from __future__ import annotations

from shockmodel.variables import cf_attributes

VARIABLES: dict[str, tuple[str, str]] = {
    # coordinates
    "time": ("s", "time since the release"),
    "x": ("m", "position along the chute from its upper end (cell centre)"),
    "force_time": ("s", "time since the release (end of each force averaging interval)"),
    "thermo_time": ("s", "time since the release (LIGGGHTS progress lines)"),
    "kinetic_energy": ("J", "translational kinetic energy of the flowing particles (LIGGGHTS log)"),
    # depth-averaged fields
    "mass_per_area": ("kg m-2", "depth-integrated mass per unit bed area"),
    "momentum_per_area": ("kg m-1 s-1", "depth-integrated downslope momentum per unit bed area"),
    "solid_volume_per_area": ("m", "depth-integrated solid volume per unit bed area"),
    "thickness": ("m", "flow thickness"),
    "velocity": ("m s-1", "depth-averaged downslope velocity (mass weighted)"),
    "volume_fraction": ("1", "depth-averaged solid volume fraction"),
    "froude": ("1", "Froude number u / sqrt(g h cos(slope))"),
    # impact diagnostics
    "runup": ("m", "run-up h_dz: thickness of the material within one d50 of the wall"),
    "dead_zone_length": ("m", "dead-zone length l_dz along the bed"),
    "dead_zone_area": ("m2", "side-view area of the dead zone"),
    "dead_zone_mass": ("kg", "mass of the dead zone"),
    "dead_zone_volume_fraction": ("1", "solid volume fraction of the dead zone"),
    "dead_zone_shape_coefficient": ("1", "dead-zone shape coefficient c_dz = area / (l_dz h_dz)"),
    "bore_position": ("m", "position x_s of the bore (upslope end of the dead zone)"),
    "h1": ("m", "incoming thickness averaged over the window upstream of the bore"),
    "u1": ("m s-1", "incoming velocity averaged over the window upstream of the bore"),
    "phi1": ("1", "incoming volume fraction averaged over the window upstream of the bore"),
    "h1_section": ("m", "incoming thickness in the cell just upstream of the bore"),
    "u1_section": ("m s-1", "incoming velocity in the cell just upstream of the bore"),
    "phi1_section": ("1", "incoming volume fraction in the cell just upstream of the bore"),
    "particle_count": ("1", "number of flowing particles in the frame"),
    "total_mass": ("kg", "mass of the flowing particles in the frame"),
    # forces
    "force_wall": ("N", "wall-normal force on the wall (averaged over each interval)"),
    "force_wall_y": ("N", "cross-slope force on the wall"),
    "force_wall_z": ("N", "bed-normal (shear) force on the wall"),
    "force_bed_x": ("N", "downslope (friction) force on the bed"),
    "force_bed_y": ("N", "cross-slope force on the bed"),
    "force_bed_z": ("N", "bed-normal force on the bed"),
}


def attrs_of(name: str) -> dict[str, str]:
    """CF attributes (``units``, ``long_name``) of a declared fields-file variable."""
    return cf_attributes(VARIABLES, name)
