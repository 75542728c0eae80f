"""Camera profiles and the editable colour/shape table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler.vision.homography import CornerFitter, apply_homography, load_calibration
from lfdc.compiler.vision.objects import ColourShapeDetector, colour_of_bgr
from lfdc.compiler.vision.profile import (
    ProfileError,
    default_profile,
    load_camera_profile,
    load_object_profile,
)
from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.errors import VisionError


def test_default_profile_describes_the_rendered_setup() -> None:
    p = default_profile()
    assert (p.table.width_m, p.table.height_m) == (0.8, 0.6)
    assert p.aruco.dictionary == "DICT_4X4_50"
    assert p.corner_markers.ids == {
        "lower_left": 46,
        "lower_right": 47,
        "upper_right": 48,
        "upper_left": 49,
    }
    pts = p.corner_points_table()
    assert np.allclose(np.mean(pts[46], axis=0), (0.035, 0.035))
    assert np.allclose(np.mean(pts[48], axis=0), (0.765, 0.565))
    # upright: corner 0 -> 1 runs along +x at the top (+y) edge
    assert pts[46][0][1] > pts[46][3][1] and pts[46][1][0] > pts[46][0][0]


@pytest.mark.parametrize("name", sorted(PALETTE_BGR))
def test_every_palette_colour_is_in_the_table(name: str) -> None:
    assert colour_of_bgr(PALETTE_BGR[name], default_profile().object_profile()) == name


def test_profile_errors_are_positioned(tmp_path: Path) -> None:
    bad = tmp_path / "lab.yaml"
    bad.write_text(
        "name: lab\ntable: {width_m: 1.0, height_m: -2}\ncorner_markers:\n  ids: {lower_left: 1}\n  size_m: 0.05\n  inset_m: 0.03\nfoo: 1\n"
    )
    with pytest.raises(ProfileError) as exc:
        load_camera_profile(bad)
    text = str(exc.value)
    assert "lab.yaml:2:" in text and "height_m" in text
    assert "missing corner(s)" in text and "unknown key 'foo'" in text


def test_a_new_colour_and_a_lab_profile(tmp_path: Path) -> None:
    table = tmp_path / "objects.yaml"
    table.write_text(
        "colours:\n  teal: {hue: [[80, 90]], sat: [100, 255], val: [40, 255]}\n"
        "shapes:\n  puck: {template: circle}\n"
    )
    lab = tmp_path / "lab.yaml"
    lab.write_text(
        "name: otherlab\ntable: {width_m: 1.2, height_m: 0.9}\n"
        "aruco: {dictionary: DICT_6X6_250}\n"
        "corner_markers: {ids: {lower_left: 0, lower_right: 1, upper_right: 2, upper_left: 3}, size_m: 0.08, inset_m: 0.06}\n"
        "objects: objects.yaml\n"
    )
    p = load_camera_profile(lab)
    obj = p.object_profile()
    assert list(obj.colours) == ["teal"] and obj.shapes["puck"].template == "circle"
    assert load_object_profile(table) == obj
    ColourShapeDetector(obj)  # builds from any table


def test_unknown_dictionary_is_a_vision_error() -> None:
    from lfdc.markers import aruco_dictionary

    with pytest.raises(VisionError, match="DICT_9X9"):
        aruco_dictionary("DICT_9X9_1")


def test_calibration_file_roundtrip(tmp_path: Path) -> None:
    h = np.array([[1 / 700, 0, -40 / 700], [0, -1 / 700, 450 / 700], [0, 0, 1]])
    f = tmp_path / "cal.json"
    f.write_text('{"homography": ' + str(h.tolist()) + "}")
    assert np.allclose(load_calibration(f), h)
    f.write_text('{"homography": [1, 2]}')
    with pytest.raises(VisionError, match=r"cal\.json"):
        load_calibration(f)


def test_homography_fit_is_exact_on_exact_corners() -> None:
    from lfdc.compiler.vision.aruco import MarkerDetections

    p = default_profile()
    truth = np.array([[700.0, 0, 40], [0, -700, 450], [0, 0, 1]])  # table -> pixel
    inv = np.linalg.inv(truth)
    pts = p.corner_points_table()
    ids = np.array(list(pts))
    corners = np.stack([apply_homography(truth, np.asarray(pts[i])) for i in ids])
    h, err = CornerFitter(p).fit(MarkerDetections(ids, corners))
    assert err < 1e-3 and np.allclose(h, inv / inv[2, 2], atol=1e-6)
