"""The correlation labeler: radar tracks aligned to the camera's frame times (`align`), associated with
the camera tracks by Pearson correlation of displacements (`associate`), labeled with the teacher's
activity probabilities (`labeler`). See `radteach.label.labeler` for the whole flow."""

from radteach.label.align import RadarTracks, align_track
from radteach.label.associate import OffsetEstimate, estimate_offset
from radteach.label.labeler import AssociationTable, LabeledSet, Labeler, LabelSettings, WindowTable

__all__ = [
    "AssociationTable",
    "LabelSettings",
    "LabeledSet",
    "Labeler",
    "OffsetEstimate",
    "RadarTracks",
    "WindowTable",
    "align_track",
    "estimate_offset",
]
