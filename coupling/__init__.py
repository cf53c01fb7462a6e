"""LIGGGHTS coupling: scenes, decks, runs, and the conversion of DEM output into fields."""
