"""The research questions and their reports, read from finished campaigns.

Above :mod:`coupling.campaign` in the layer rule: only the command line, the study's scripts and the tests import it.
"""
