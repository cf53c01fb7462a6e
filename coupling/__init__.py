"""wallimpact: LIGGGHTS campaigns of granular impacts on a rigid wall, turned into fields and fed to the shock model.

The data flows one way, and the subpackages are its layers; each imports only
the layers below it (``tests/test_layers.py`` reads every import and checks):

1. :mod:`coupling.records`, :mod:`coupling.atomic`, :mod:`coupling.provenance`:
   typed configuration records and the TOML loader; files written atomically;
   the package's version and commit.  They import no other layer.
2. :mod:`coupling.dem`: scene -> deck -> LIGGGHTS run, and the case directory
   that owns every per-case file name.
3. :mod:`coupling.fields`: dumps and logs -> depth-averaged fields, dead zone,
   incoming flow (netCDF).
4. :mod:`coupling.depthavg`: the depth-averaged tier, an engine beside the DEM.
5. :mod:`coupling.analysis`: the shock model fed with a case's fields, force
   measures, statistics over packings, figures.
6. :mod:`coupling.campaign`: sweeps of scenes run on MPI ranks, the ledger, the
   campaign Dataset.
7. :mod:`coupling.study`: the research questions and their reports, read from
   finished campaigns.
8. :mod:`coupling.cli`: the ``wallimpact`` command.

:mod:`shockmodel` is a standalone library beneath all of them; it imports
nothing of :mod:`coupling`.  The layers upstream of the model (``dem`` and
``fields``) use only its constants and variable tables.
"""
