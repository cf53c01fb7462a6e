"""The shock model against the DEM fields, for a case and a campaign.

Model on a case, force measures, statistics over packings, figures.  The research questions and their reports
are one layer up, in :mod:`coupling.study`.
"""
