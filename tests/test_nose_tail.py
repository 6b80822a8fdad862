"""Which tip is the nose (flyby.photogrammetry.nose_tail.nose_end), on silhouettes drawn in the
axis frame."""

import numpy as np
import pytest

from flyby.photogrammetry.nose_tail import AxisFrame, nose_end

R0 = 50
E = np.array([1.0, 0.0])          # axis frame columns along image u
NVEC = np.array([0.0, 1.0])       # frame rows grow image-down: image-up is row - 1


def fuselage(fin_at=None, blunt_at=None):
    """A body 12 rows thick from column 10 to 90 about row R0; a fin 30 rows tall at one
    end; the belly deep near the blunt end and shallow near the other (the tail cone)."""
    m = np.zeros((100, 100), bool)
    m[R0 - 6:R0 + 7, 10:91] = True
    if fin_at == "left":
        m[R0 - 30:R0, 12:24] = True
    elif fin_at == "right":
        m[R0 - 30:R0, 77:89] = True
    if blunt_at is not None:
        thin = slice(10, 20) if blunt_at == "right" else slice(81, 91)
        m[R0 + 3:R0 + 7, thin] = False        # the tail cone: shallow below the axis
    return m


@pytest.mark.parametrize(("fin", "blunt", "right", "evidence"), [
    ("left", None, True, "fin"),
    ("right", None, False, "fin"),
    (None, "right", True, "taper"),
    (None, "left", False, "taper"),
    ("left", "right", True, "fin and taper"),
])
def test_the_fin_and_the_taper_tell_the_nose(fin, blunt, right, evidence):
    m = fuselage(fin, blunt)
    assert nose_end(AxisFrame(m, m, R0, NVEC, E), 10.0, 90.0) == (right, evidence)


def test_contradicting_or_missing_evidence_is_ambiguous_and_the_direction_decides():
    m = fuselage("right", "right")            # the fin at the blunt end
    right, ev = nose_end(AxisFrame(m, m, R0, NVEC, E), 10.0, 90.0)
    assert ev.startswith("ambiguous: the fin stands at the blunt end")
    plain = fuselage()
    assert nose_end(AxisFrame(plain, plain, R0, NVEC, E), 10.0, 90.0)[1].startswith("ambiguous")
    for sign in (+1.0, -1.0):
        assert nose_end(AxisFrame(m, m, R0, NVEC, E), 10.0, 90.0, nose_direction=sign) == (
            sign > 0, "direction of flight")


def test_the_taper_is_not_used_seen_obliquely_and_a_faint_fin_on_the_low_mask():
    m = fuselage(None, "right")
    assert nose_end(AxisFrame(m, m, R0, NVEC, E), 10.0, 90.0, side_angle_deg=50.0)[1].startswith(
        "ambiguous")
    body, low = fuselage(), fuselage("left")   # the fin only above the lower threshold
    assert nose_end(AxisFrame(body, low, R0, NVEC, E), 10.0, 90.0) == (True, "fin")
