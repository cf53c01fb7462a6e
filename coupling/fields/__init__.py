"""From a finished LIGGGHTS case to depth-averaged fields.

Dump readers, coarse-graining, dead zone, incoming flow, the fields file and many of them along ``case``.
"""
