"""The depth-averaged tier: an engine beside the DEM, fed by a scene, writing the DEM conversion's fields."""
