"""The DEM side: typed scenes, decks composed from fragments, STL meshes, LIGGGHTS runs and their logs, the case directory."""
