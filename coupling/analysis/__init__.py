"""The shock model against the DEM fields: model on a case, force measures, the study and its report, figures, model sweeps."""
