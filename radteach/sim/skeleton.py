"""The simulated human skeleton: joint names (COCO-17 first), body segments and their proportions.

Shared by the motion models (`sim.humans`), the radar scatterers (`sim.scatterers`) and the camera
renderer (`sim.camera`). Lengths are fractions of the body height H (Boulic–Thalmann / Winter
anthropometry as quoted in DESIGN.md); radii are the ellipsoid semi-axes a = b in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

from radteach.coco import COCO17_EDGES, COCO17_NAMES  # noqa: F401 (re-exported)

# COCO-17 keypoints in their standard order, then the extra joints the body model needs.
EXTRA_NAMES: tuple[str, ...] = ("head_top", "neck", "pelvis", "left_toe", "right_toe", "left_hand", "right_hand")
JOINT_NAMES: tuple[str, ...] = COCO17_NAMES + EXTRA_NAMES
JOINT = {name: i for i, name in enumerate(JOINT_NAMES)}
NUM_JOINTS = len(JOINT_NAMES)
COCO17 = slice(0, 17)

# Body proportions as fractions of the height H.
LENGTHS = {
    "head": 0.130,
    "torso": 0.288,  # pelvis to neck
    "upper_leg": 0.245,
    "lower_leg": 0.246,
    "foot": 0.143,
    "upper_arm": 0.188,
    "lower_arm": 0.152,
    "hand": 0.108,
    "shoulder_width": 0.259,
    "hip_width": 0.191,
}
LEG_LENGTH = 0.491  # hip-joint height / H (Boulic–Thalmann)


@dataclass(frozen=True)
class Segment:
    """A rigid body segment between two joints, modelled as an ellipsoid (radar) or capsule (camera).

    radius_m: semi-axes a = b of the ellipsoid (the third semi-axis is half the joint distance).
    material: clothing group for the renderer: ``skin``, ``shirt``, ``trousers`` or ``shoes``.
    """

    name: str
    joint_a: str
    joint_b: str
    radius_m: float
    material: str


SEGMENTS: tuple[Segment, ...] = (
    Segment("head", "neck", "head_top", 0.10, "skin"),
    Segment("torso", "pelvis", "neck", 0.15, "shirt"),
    Segment("pelvis", "left_hip", "right_hip", 0.11, "trousers"),
    Segment("left_upper_arm", "left_shoulder", "left_elbow", 0.06, "shirt"),
    Segment("right_upper_arm", "right_shoulder", "right_elbow", 0.06, "shirt"),
    Segment("left_forearm", "left_elbow", "left_wrist", 0.05, "shirt"),
    Segment("right_forearm", "right_elbow", "right_wrist", 0.05, "shirt"),
    Segment("left_hand", "left_wrist", "left_hand", 0.04, "skin"),
    Segment("right_hand", "right_wrist", "right_hand", 0.04, "skin"),
    Segment("left_thigh", "left_hip", "left_knee", 0.07, "trousers"),
    Segment("right_thigh", "right_hip", "right_knee", 0.07, "trousers"),
    Segment("left_shank", "left_knee", "left_ankle", 0.055, "trousers"),
    Segment("right_shank", "right_knee", "right_ankle", 0.055, "trousers"),
    Segment("left_foot", "left_ankle", "left_toe", 0.045, "shoes"),
    Segment("right_foot", "right_ankle", "right_toe", 0.045, "shoes"),
)
SEGMENT_JOINTS = tuple((JOINT[s.joint_a], JOINT[s.joint_b]) for s in SEGMENTS)

ACTIVITIES: tuple[str, ...] = ("walking", "running", "falling", "unknown")
