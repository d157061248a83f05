"""Marker-to-landmark mapping files: addressing markers by their index ("#3")."""

import json

import numpy as np
import pytest

from skatesim.errors import ParameterError, TrialFormatError
from skatesim.io.mapping import (apply_mapping, index_key, read_mapping, resolve_mapping,
                                 resolve_mapping_indices)
from skatesim.io.trc import read_trc

# Two markers share the label "LHeel" (a hand-merged export): only their position tells them apart.
LABELS = ["RKnee", "LHeel", "LHeel", "RAnkle"]


def test_index_keys_tell_apart_markers_that_share_a_label():
    mapping = {"#1": "l_heel", "#2": "l_blade_back", "RKnee": "r_knee"}
    assert apply_mapping(LABELS, mapping) == ["r_knee", "l_heel", "l_blade_back", "rankle"]
    assert resolve_mapping_indices(LABELS, mapping) == {0: "r_knee", 1: "l_heel", 2: "l_blade_back"}


def test_a_repeated_label_cannot_be_addressed_by_name_and_the_error_lists_its_indices():
    with pytest.raises(ParameterError, match=r"'LHeel' occurs 2 times.*indices 1, 2.*\"#1\""):
        apply_mapping(LABELS, {"LHeel": "l_heel"}, where="x.trc")
    # without a mapping the two copies collide, and the message suggests index keys
    with pytest.raises(TrialFormatError, match=r"both become landmark 'lheel'.*indices 1 and 2.*#1"):
        apply_mapping(LABELS)


def test_index_out_of_range_names_the_marker_count():
    with pytest.raises(ParameterError, match=r"'#4'.*index 4.*has 4 marker\(s\) \(indices 0 to 3"):
        apply_mapping(LABELS, {"#4": "l_knee"}, where="x.trc")


def test_a_marker_mapped_by_name_and_by_index_is_refused():
    with pytest.raises(ParameterError, match="mapped twice"):
        apply_mapping(LABELS, {"RKnee": "r_knee", "#0": "r_knee_2"})


def test_resolve_mapping_keeps_its_label_keyed_result():
    assert resolve_mapping(["RKNE ", "R-Ankle"], {"rkne": "r_knee", "#1": "r_ankle"}) == {
        "RKNE ": "r_knee", "R-Ankle": "r_ankle"}
    with pytest.raises(ParameterError, match="occurs more than once"):
        resolve_mapping(LABELS, {"#1": "l_heel", "#2": "l_blade_back"})


def test_index_key_parsing():
    assert [index_key(k) for k in ("#0", "#12", " # 3", "#a", "RKNE", "3")] == [0, 12, 3, None, None, None]


def test_mapping_files_with_index_keys(tmp_path):
    j = tmp_path / "m.json"
    j.write_text(json.dumps({"#1": "l_heel", "#2": "l_blade_back"}))
    assert read_mapping(j) == {"#1": "l_heel", "#2": "l_blade_back"}
    c = tmp_path / "m.csv"
    # "#1,..." and "#2;..." are entries; "# a comment" and "#2 is ..." (no separator after the digits) are comments
    c.write_text("marker,landmark\n# a comment\n#1,l_heel\n#2 is the copy; not an entry\n#2;l_blade_back\n")
    assert read_mapping(c) == {"#1": "l_heel", "#2": "l_blade_back"}
    c.write_text("# comment\n#1,l_heel\n#2,l_blade_back\nRKnee,r_knee\n")
    assert read_mapping(c) == {"#1": "l_heel", "#2": "l_blade_back", "RKnee": "r_knee"}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"#one": "l_heel"}))
    with pytest.raises(TrialFormatError, match="not an index key"):
        read_mapping(bad)
    dup = tmp_path / "dup.json"
    dup.write_text('{"#1": "l_heel", "# 1": "l_toe"}')
    with pytest.raises(TrialFormatError, match="more than once"):
        read_mapping(dup)


def _write_trc(path, names, xyz, rate=100.0, units="m"):
    n, m = xyz.shape[:2]
    head = ["PathFileType\t4\t(X/Y/Z)\tx.trc",
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
            f"{rate:g}\t{rate:g}\t{n}\t{m}\t{units}\t{rate:g}\t1\t{n}",
            "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
            "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(m)),
            ""]
    rows = [f"{i + 1}\t{i / rate:.6f}\t" + "\t".join(f"{v:.6f}" for v in xyz[i].ravel()) for i in range(n)]
    path.write_text("\n".join(head + rows) + "\n")


@pytest.mark.filterwarnings("ignore:.*duplicate marker name")  # the TRC reader's note on the repeat
def test_trc_with_a_repeated_label_reads_with_an_index_mapping(tmp_path):
    rng = np.random.default_rng(5)
    xyz = rng.normal(0.0, 0.2, (20, 4, 3)) + np.array([[0, 0.5, 0], [0, 0.1, 0.2], [0.2, 0.05, 0.2], [0, 0.1, 0]])
    p = tmp_path / "dup.trc"
    _write_trc(p, LABELS, xyz)
    tr = read_trc(p, frame="project", mapping={"#1": "l_heel", "#2": "l_blade_back"})
    # the file's third triplet (index 2) lands in l_blade_back, the second in l_heel
    np.testing.assert_allclose(tr["l_blade_back_x"], np.round(xyz[:, 2, 0], 6))
    np.testing.assert_allclose(tr["l_heel_z"], np.round(xyz[:, 1, 2], 6))
    with pytest.raises(ParameterError, match=r"has 4 marker\(s\)"):
        read_trc(p, frame="project", mapping={"#9": "l_heel"})
