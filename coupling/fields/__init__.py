"""From a finished LIGGGHTS case to depth-averaged fields: dump readers, coarse-graining, dead zone, incoming flow, the fields file."""
