"""The DEM side: typed scenes, decks from fragments, STL meshes, LIGGGHTS runs and logs, the case directory."""
