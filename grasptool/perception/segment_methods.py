"""The names of the segmentation methods, apart from their code: `segment --help` and
`grasp --help` list them without loading what the methods import (scipy.spatial, about half a
second)."""

METHODS = ("euclidean", "region_growing", "lccp")
# The thesis's clustering (section 3.2.2): its reproductions pin it. The default is LCCP, chosen
# by measurement on real cluttered tables (results/tables/segment_real.md, docs/segment.md).
THESIS_METHOD = "euclidean"
