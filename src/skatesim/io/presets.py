"""Keypoint presets: the marker names of video pose-estimation formats -> skatesim landmarks.

Markerless capture (OpenPose, AlphaPose / RTMPose through Pose2Sim, OpenCap,
MediaPipe BlazePose) writes keypoints under the names of the detector's
skeleton. ``point-mass-grf`` (Zhu et al.) needs the 33 landmarks of
:data:`skatesim.kinematics.keypoints.KEYPOINTS`, four of them on the skate
blades, which no video detector has. A preset knows one format's names:

:func:`detect_preset`
    Which format a file's marker labels come from (or None).
:func:`preset_mapping`
    The marker-to-landmark mapping of a file in that format (the ``mapping=``
    of :func:`skatesim.io.trc.read_trc` and :func:`skatesim.io.c3d.read_c3d`;
    a repeated label is addressed by index, ``"#i"``).
:func:`complete_keypoints`
    After reading: the landmarks the format lacks, built from the ones it has
    (the proxies below), so that the trial has all 33; each one recorded in
    ``metadata["keypoint_proxies"]`` and a warning.

Names are compared after dropping case and every character other than
letters and digits, so ``LEFT_HEEL``, ``left_heel``, ``leftHeel`` and
``Left Heel`` are one name (``LHeel`` is another, the HALPE/BODY_25 form).

Proxies (see ``docs/markerless_presets.md`` for the measured effect)
--------------------------------------------------------------------
blade back, blade front
    The heel, and the mid-point of big and little toe (HALPE_26, BODY_25: a
    line through the middle of the forefoot, where a long-track blade is
    mounted) or the foot tip (BlazePose ``foot_index``), each moved
    :data:`BOOT_HEIGHT` (8 cm) down along the foot-plane normal (big toe,
    little toe, heel), onto the blade's bottom line. Geometric model: the
    virtual skater's boot (:mod:`skatesim.virtual.markerless`): heel and toes
    8 cm above the blade's bottom line along the skate's up axis, the heel
    9 cm and the toes 8 cm inside the blade's ends, the big toe 3 cm medial and
    the little toe 3.5 cm lateral of the blade line. Only the heading of the
    back -> front line (steer) and the level difference of the two fronts
    (stroke detection) are read from the blade points, so the shorter
    baseline does not matter; moving down along the normal keeps the front
    heights from changing with the lean (``0.08 (1 - cos lean)``, 2.3 cm at
    45 deg). The big toe alone is *not* used for the front when the little
    toe exists: it sits 3 cm medial of the blade line, which turns the
    heading about 7 deg inward.
little toe (BlazePose: no toes but the foot tip)
    Put 6.5 cm lateral of the heel -> foot-tip line at 90 % of its length, in
    the plane through that line and the ankle: the ankle sits above the
    blade's centre line, so the foot-plane normal - and the skate lean
    computed from it - is the tilt of the ankle above the blade.
neck, nose, head (COCO_17, BlazePose, OpenCap without face points)
    neck: the mid-shoulder point; nose: mid-eyes, else mid-ears, else 12 cm
    beyond the neck along the mid-hip -> neck line; head: mid-ears, else the
    nose. The head segment's COM is the nose (Table 5), 7 % of the mass.
eyes, ears, thumbs, little fingers
    The nose (eyes, ears) and the wrist (fingers): ``point-mass-grf`` reads
    none of them (the hand COM is the wrist), they only complete the set.

COCO_17 has no foot points; blade heading and lean cannot be formed from it,
so :func:`complete_keypoints` refuses it with a message naming the missing
landmarks and the formats that do work.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from skatesim.errors import MissingSignalError, ParameterError
from skatesim.io.mapping import normalise_marker_name
from skatesim.kinematics.keypoints import KEYPOINTS
from skatesim.trial import Trial

__all__ = [
    "Preset", "PRESETS", "PRESET_NAMES", "AUTO", "canonical_name", "detect_preset",
    "resolve_preset", "preset_mapping", "complete_keypoints", "proxy_landmarks", "MIN_COVERAGE",
    "BLADE_LANDMARKS", "BOOT_HEIGHT",
]

#: The value of ``--preset`` that asks for :func:`detect_preset`.
AUTO = "auto"

#: Share of a format's names a file must have for :func:`detect_preset` to name it.
#: 0.8 accepts Pose2Sim TRC exports that leave out the face points (BODY_25
#: without eyes and ears: 21 of 25) and OpenCap's BODY_25 set without the face
#: (20 of 25), but not a marker set that only shares the limb names.
MIN_COVERAGE = 0.8

#: The four blade landmarks no video format has.
BLADE_LANDMARKS = ("r_blade_front", "r_blade_back", "l_blade_front", "l_blade_back")

_SIDES = {"r": ("r", "right"), "l": ("l", "left")}


def canonical_name(name: str) -> str:
    """Comparison key of a keypoint name: lower case, letters and digits only.

    Examples
    --------
    >>> [canonical_name(n) for n in ("LEFT_FOOT_INDEX", "leftFootIndex", "L.Heel", " RBigToe ")]
    ['leftfootindex', 'leftfootindex', 'lheel', 'rbigtoe']
    """
    return re.sub(r"[^0-9a-z]", "", str(name).lower())


def _sided(part_names: Sequence[str], landmark: str, prefixes: Sequence[str]) -> dict[str, str]:
    out = {}
    for s, (short, long) in _SIDES.items():
        for part in part_names:
            for pre in prefixes:
                p = short if pre == "short" else long
                out[canonical_name(p + part)] = f"{s}_{landmark}"
    return out


# Canonical format name -> landmark, shared by the presets (a name means the same
# body point in every format that uses it).
_ALIASES: dict[str, str] = {"nose": "nose", "neck": "neck", "head": "head", "headtop": "head"}
for _part, _lm in (("shoulder", "shoulder"), ("elbow", "elbow"), ("wrist", "wrist"), ("hip", "hip"),
                   ("knee", "knee"), ("ankle", "ankle"), ("heel", "heel"), ("eye", "eye"),
                   ("ear", "ear"), ("thumb", "thumb"), ("pinky", "little_finger"),
                   ("bigtoe", "big_toe"), ("smalltoe", "little_toe")):
    _ALIASES.update(_sided([_part], _lm, ("short", "long")))
# BlazePose's foot tip; Pose2Sim writes it as {R,L}BigToe.
_ALIASES.update(_sided(["footindex"], "big_toe", ("long",)))


@dataclass(frozen=True)
class Preset:
    """One keypoint format.

    Attributes
    ----------
    name : str
        Preset name (``--preset NAME``).
    description : str
        The detector / exporter and where the names come from.
    names : tuple of str
        The format's keypoint names in its index order (alternative
        spellings of one point joined by ``|``, e.g. ``"MidHip|CHip"``).
    front : {"toes", "tip"}
        How the blade front is formed: mid-point of big and little toe, or the
        foot tip (BlazePose ``foot_index``, mapped to ``big_toe``).
    """

    name: str
    description: str
    names: tuple[str, ...]
    front: str = "toes"

    def keys(self) -> list[set[str]]:
        """Canonical spellings of each name (a set per point)."""
        return [{canonical_name(a) for a in n.split("|")} for n in self.names]

    def landmark_of(self, label: str) -> str | None:
        """The landmark a label of this format stands for, or None (not used)."""
        key = canonical_name(label)
        if not any(key in k for k in self.keys()):
            return None
        return _ALIASES.get(key)


_HALPE_26 = (
    "Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow", "RElbow",
    "LWrist", "RWrist", "LHip", "RHip", "LKnee", "RKnee", "LAnkle", "RAnkle", "Head", "Neck",
    "Hip", "LBigToe", "RBigToe", "LSmallToe", "RSmallToe", "LHeel", "RHeel",
)
_COCO_17 = _HALPE_26[:17]
_BODY_25 = (
    "Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",
    "MidHip|CHip", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye",
    "REar", "LEar", "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel",
)
_BLAZEPOSE = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left|left_mouth", "mouth_right|right_mouth",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_pinky", "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb",
    "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_heel", "right_heel", "left_foot_index", "right_foot_index",
)
_BLAZEPOSE_POSE2SIM = (
    "Nose", "LEye", "REye", "LShoulder", "RShoulder", "LElbow", "RElbow", "LWrist", "RWrist",
    "LPinky", "RPinky", "LIndex", "RIndex", "LThumb", "RThumb", "LHip", "RHip", "LKnee", "RKnee",
    "LAnkle", "RAnkle", "LHeel", "RHeel", "LBigToe", "RBigToe",
)

#: The presets by name.
PRESETS: dict[str, Preset] = {p.name: p for p in (
    Preset("HALPE_26", "AlphaPose / RTMPose HALPE_26 (26 body and foot keypoints), as Pose2Sim "
           "writes them to TRC (Pose2Sim skeletons.py); also the body part of HALPE_68/136 and "
           "COCO_133", _HALPE_26),
    Preset("BODY_25", "OpenPose BODY_25 (OpenPose doc 02_output.md; Pose2Sim writes MidHip as "
           "CHip; OpenCap's video keypoints use these names)", _BODY_25),
    Preset("COCO_17", "COCO 17 keypoints (RTMPose, YOLO-pose, OpenPifPaf ...; names as Pose2Sim "
           "writes them): no foot points, not enough for point-mass-grf", _COCO_17),
    Preset("BLAZEPOSE", "MediaPipe BlazePose 33 landmarks (PoseLandmark enum: NOSE ... "
           "RIGHT_FOOT_INDEX; upper-case, lower-case and camelCase forms)", _BLAZEPOSE, "tip"),
    Preset("BLAZEPOSE_POSE2SIM", "MediaPipe BlazePose as Pose2Sim writes it to TRC (HALPE-style "
           "names; the foot tip foot_index written as {R,L}BigToe)", _BLAZEPOSE_POSE2SIM, "tip"),
)}

#: Preset names in :data:`PRESETS` order.
PRESET_NAMES = tuple(PRESETS)


def _preset(name: str) -> Preset:
    key = str(name).strip().upper().replace("-", "_")
    if key not in PRESETS:
        raise ParameterError(
            f"unknown keypoint preset {name!r}; choose one of {', '.join(PRESET_NAMES)} or "
            f"{AUTO!r} (detect it from the marker names)"
        )
    return PRESETS[key]


def _coverage(preset: Preset, keys: set[str]) -> tuple[int, float]:
    found = sum(1 for k in preset.keys() if k & keys)
    return found, found / len(preset.names)


def detect_preset(labels: Iterable[str]) -> str | None:
    """The keypoint format a file's marker labels come from.

    Parameters
    ----------
    labels : iterable of str
        The file's marker labels.

    Returns
    -------
    str or None
        The name in :data:`PRESETS` whose names the labels cover best, among
        those covered at least :data:`MIN_COVERAGE`; ties go to the format with
        more names found. None when no format is covered enough (a lab's own
        marker set) or when the labels already use skatesim's landmark names
        (any of :data:`BLADE_LANDMARKS` present).

    Examples
    --------
    >>> detect_preset(["Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow",
    ...                "RElbow", "LWrist", "RWrist", "LHip", "RHip", "LKnee", "RKnee", "LAnkle",
    ...                "RAnkle"])
    'COCO_17'
    >>> detect_preset(["RKNE", "LKNE", "RASI"]) is None
    True
    """
    labels = [str(lab) for lab in labels]
    if any(normalise_marker_name(lab) in BLADE_LANDMARKS for lab in labels):
        return None  # already skatesim's landmark names (a Zhu et al. keypoint file)
    keys = {canonical_name(lab) for lab in labels}
    best = None
    for name, preset in PRESETS.items():
        found, cover = _coverage(preset, keys)
        if cover >= MIN_COVERAGE and (best is None or (found, cover) > best[:2]):
            best = (found, cover, name)
    return None if best is None else best[2]


def resolve_preset(name: str, labels: Sequence[str]) -> str:
    """The preset a ``--preset`` value means for a file: ``"auto"`` detected, others checked.

    Parameters
    ----------
    name : str
        A preset name (case-insensitive) or ``"auto"``.
    labels : sequence of str
        The file's marker labels.

    Returns
    -------
    str
        A key of :data:`PRESETS`.

    Raises
    ------
    ParameterError
        Unknown name; ``"auto"`` and no format recognised.
    """
    labels = [str(lab) for lab in labels]
    if str(name).strip().lower() != AUTO:
        return _preset(name).name
    found = detect_preset(labels)
    if found is None:
        raise ParameterError(
            f"--preset auto: the marker names ({', '.join(l.strip() for l in labels[:8])}"
            f"{', ...' if len(labels) > 8 else ''}) match none of the keypoint formats "
            f"{', '.join(PRESET_NAMES)}; name the preset or give a mapping file (--mapping)"
        )
    return found


def preset_mapping(name: str, labels: Sequence[str]) -> dict[str, str]:
    """Marker-to-landmark mapping of a file in a keypoint format.

    Parameters
    ----------
    name : str
        A preset name (:data:`PRESET_NAMES`, case-insensitive) or ``"auto"``
        (:func:`detect_preset`).
    labels : sequence of str
        The file's marker labels in file order.

    Returns
    -------
    dict of str to str
        File label -> landmark for every label the format maps; a label that
        occurs more than once is keyed by its index, ``"#i"``, and only its
        first occurrence is mapped (the copies keep their default name; map
        them by hand if they are a different point). Labels the format does
        not use (e.g. ``Hip``, ``left_eye_inner``) are left out: they keep
        their snake_case name. Pass it as ``mapping=`` to the readers, then
        call :func:`complete_keypoints`.

    Raises
    ------
    ParameterError
        Unknown preset; ``"auto"`` and no format recognised (lists the
        presets); the labels have none of the format's names.
    """
    labels = [str(lab) for lab in labels]
    preset = PRESETS[resolve_preset(name, labels)]
    counts: dict[str, int] = {}
    for lab in labels:
        counts[lab.strip()] = counts.get(lab.strip(), 0) + 1
    out: dict[str, str] = {}
    taken: set[str] = set()
    for i, lab in enumerate(labels):
        lm = preset.landmark_of(lab)
        if lm is None or lm in taken:
            continue  # not a point of the format, or a copy of one already mapped
        out[f"#{i}" if counts[lab.strip()] > 1 else lab.strip()] = lm
        taken.add(lm)
    if not out:
        raise ParameterError(
            f"keypoint preset {preset.name}: none of the marker names "
            f"({', '.join(l.strip() for l in labels[:8])}) is one of its names "
            f"({', '.join(preset.names[:6])}, ...); choose another preset or --preset auto"
        )
    return out


# ----------------------------------------------------------------------- proxies
def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


# A proxy rule: (landmark, inputs, builder, description); the first rule of a landmark
# whose inputs all exist is used. Builders take the (N, 3) inputs in order.
_TRUNK_NOSE = 0.12  # m beyond the neck along mid-hip -> neck (head COM of a crouched skater)
_TOE_WIDTH = 0.065  # m between big and little toe (the virtual skater's boot; adult foot 6-8 cm)
_TOE_AT = 0.9       # little toe at this fraction of the heel -> foot-tip line

#: Height (m) of the foot keypoints above the blade's bottom line, along the foot-plane
#: normal: the virtual skater's boot (heel and toes 8 cm up, :mod:`skatesim.virtual.markerless`);
#: a long-track blade with its tubes is 5-6 cm, the heel and toe points 2-3 cm above the sole.
BOOT_HEIGHT = 0.08


def _mid(a, b):
    return 0.5 * (a + b)


def _beyond_neck(neck, rh, lh):
    return neck + _TRUNK_NOSE * _unit(neck - _mid(rh, lh))


def _foot_normal(big, little, heel):
    # Upward unit normal of the foot plane, as skatesim.kinematics.pose.foot_normal.
    n = _unit(np.cross(big - heel, little - heel))
    return np.where(n[..., 2:3] < 0, -n, n)


def _blade_point(which):
    def build(big, little, heel):
        base = {"back": heel, "toes": _mid(big, little), "tip": big}[which]
        return base - BOOT_HEIGHT * _foot_normal(big, little, heel)
    return build


def _little_toe(side):
    sign = 1.0 if side == "l" else -1.0  # lateral is +y (left) for the left foot

    def build(heel, tip, ankle):
        f = _unit(tip - heel)
        u = ankle - heel
        n = _unit(u - np.sum(u * f, axis=-1, keepdims=True) * f)  # skate-up: ankle above the blade line
        lat = sign * _unit(np.cross(n, f))  # n x f points to the athlete's left
        return heel + _TOE_AT * (tip - heel) + _TOE_WIDTH * lat
    return build


def _rules(front: str):
    rules = [
        ("neck", ("r_shoulder", "l_shoulder"), _mid, "mid-point of the shoulders"),
        ("nose", ("r_eye", "l_eye"), _mid, "mid-point of the eyes"),
        ("nose", ("r_ear", "l_ear"), _mid, "mid-point of the ears"),
        ("nose", ("neck", "r_hip", "l_hip"), _beyond_neck,
         f"{_TRUNK_NOSE:g} m beyond the neck along the mid-hip -> neck line"),
        ("head", ("r_ear", "l_ear"), _mid, "mid-point of the ears (not used by point-mass-grf)"),
        ("head", ("nose",), lambda a: a.copy(), "the nose (not used by point-mass-grf)"),
    ]
    down = f"{BOOT_HEIGHT:g} m below along the foot-plane normal"
    for s in ("r", "l"):
        foot = (f"{s}_big_toe", f"{s}_little_toe", f"{s}_heel")
        rules += [
            (f"{s}_eye", ("nose",), lambda a: a.copy(), "the nose (not used by point-mass-grf)"),
            (f"{s}_ear", ("nose",), lambda a: a.copy(), "the nose (not used by point-mass-grf)"),
            (f"{s}_thumb", (f"{s}_wrist",), lambda a: a.copy(),
             "the wrist (not used: the hand COM is the wrist)"),
            (f"{s}_little_finger", (f"{s}_wrist",), lambda a: a.copy(),
             "the wrist (not used: the hand COM is the wrist)"),
            (f"{s}_little_toe", (f"{s}_heel", f"{s}_big_toe", f"{s}_ankle"), _little_toe(s),
             f"{_TOE_WIDTH:g} m lateral of the heel -> foot-tip line at {_TOE_AT:g} of its length, "
             "in the plane through that line and the ankle (skate lean = tilt of the ankle "
             "above the blade line)"),
            (f"{s}_blade_back", foot, _blade_point("back"), f"the heel, {down}"),
        ]
        if front == "toes":
            rules.append((f"{s}_blade_front", foot, _blade_point("toes"),
                          f"mid-point of big and little toe, {down}"))
        rules.append((f"{s}_blade_front", foot, _blade_point("tip"), f"the foot tip (big toe), {down}"))
    return rules


def _points_of(trial: Trial, name: str) -> np.ndarray | None:
    cols = [f"{name}_{a}" for a in "xyz"]
    if not all(c in trial for c in cols):
        return None
    return np.stack([np.asarray(trial[c], float) for c in cols], axis=1)


def proxy_landmarks(points: Mapping[str, np.ndarray], front: str = "toes") -> dict[str, tuple[np.ndarray, str]]:
    """Build the missing Zhu et al. landmarks from the ones present.

    Parameters
    ----------
    points : mapping of str to ndarray, each shape (N, 3)
        Landmark -> positions (project frame, m).
    front : {"toes", "tip"}
        Blade front from the mid-point of the toes (``"toes"``, when the little
        toe is measured) or from ``big_toe`` (``"tip"``: a foot tip such as
        BlazePose's ``foot_index``).

    Returns
    -------
    dict of str to (ndarray (N, 3), str)
        Each landmark of :data:`KEYPOINTS` absent from `points` that a rule
        could build: its positions and the rule used. Landmarks built from
        proxies are themselves inputs of later rules (the rules run in order).
    """
    if front not in ("toes", "tip"):
        raise ParameterError(f"front must be 'toes' or 'tip', got {front!r}")
    have = dict(points)
    measured_little = {s for s in "rl" if f"{s}_little_toe" in have}
    out: dict[str, tuple[np.ndarray, str]] = {}
    for lm, inputs, build, desc in _rules(front):
        if lm in have or not all(i in have for i in inputs):
            continue
        if desc.startswith("mid-point of big") and lm[0] not in measured_little:
            continue  # a proxied little toe must not steer the blade: use the foot tip instead
        values = build(*(have[i] for i in inputs))
        have[lm] = values
        out[lm] = (values, desc)
    return out


def complete_keypoints(trial: Trial, preset: str | None = None, *, front: str | None = None) -> Trial:
    """Add the landmarks a keypoint format lacks (blade points, ...) as proxies.

    Parameters
    ----------
    trial : Trial
        Keypoint trial (columns ``NAME_x/_y/_z``, project frame, m), e.g. read
        with ``mapping=preset_mapping(...)``.
    preset : str, optional
        The format (:data:`PRESET_NAMES`); sets `front`. Default: taken from
        ``metadata["keypoint_preset"]`` if there, else ``"toes"``.
    front : {"toes", "tip"}, optional
        Overrides the preset's blade-front rule (see :func:`proxy_landmarks`).

    Returns
    -------
    Trial
        A new trial with every missing landmark of :data:`KEYPOINTS` added;
        ``metadata["keypoint_proxies"]`` maps each added landmark to its
        rule, ``metadata["keypoint_preset"]`` names the preset, and
        ``metadata["warnings"]`` gets one line listing the proxies. A trial
        that already has all 33 is returned unchanged.

    Raises
    ------
    MissingSignalError
        Landmarks that no rule can build (e.g. COCO_17: no heel or toes),
        named with what they need.
    """
    if preset is None:
        preset = trial.metadata.get("keypoint_preset")
    p = _preset(preset) if preset else None
    front = front or (p.front if p else "toes")
    points = {k: v for k in KEYPOINTS if (v := _points_of(trial, k)) is not None}
    if len(points) == len(KEYPOINTS):
        return trial
    built = proxy_landmarks(points, front)
    missing = [k for k in KEYPOINTS if k not in points and k not in built]
    if missing:
        raise MissingSignalError(
            f"trial {trial.name!r}{f' ({p.name})' if p else ''}: landmark(s) {', '.join(missing)} "
            "are neither in the file nor buildable from its keypoints; point-mass-grf needs heel "
            "and big toe (or foot tip) of both feet for the blade heading and lean: use a format "
            "with foot keypoints (HALPE_26, BODY_25, BlazePose) or map them with --mapping"
        )
    signals = {}
    for lm, (values, _) in built.items():
        for a, ax in enumerate("xyz"):
            signals[f"{lm}_{ax}"] = values[:, a]
    meta = dict(trial.metadata)
    meta["keypoint_proxies"] = {lm: desc for lm, (_, desc) in built.items()}
    if p:
        meta["keypoint_preset"] = p.name
    blade = [lm for lm in built if "blade" in lm]
    note = (f"{len(built)} landmark(s) built as proxies ({', '.join(built)})"
            + ("; blade points from heel and toes: steer and stroke timing are approximate, "
               "see docs/markerless_presets.md" if blade else ""))
    meta["warnings"] = [*meta.get("warnings", []), note]
    return trial.with_signals(**signals).with_metadata(**meta)
