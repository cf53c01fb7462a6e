"""The shock model against the DEM fields.

Model on a case, force measures, the study and its report, figures, model sweeps.
"""
