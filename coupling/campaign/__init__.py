"""Campaigns: configs that sweep scenes, one case end to end, MPI scheduling, the ledger, the campaign Dataset."""
