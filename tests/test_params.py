import numpy as np
import pytest

from pma_gym.params import PMAParams


def test_table_4_1_defaults():
    p = PMAParams()
    assert (p.R, p.eta, p.T, p.p0, p.ps) == (287.0, 1.4, 298.0, 101325.0, 303975.0)
    assert (p.c, p.chi, p.h, p.f, p.ms, p.g) == (1e-7, 1.26, 0.152, 0.0145, 1.0, 9.81)
    assert (p.C, p.K, p.zdot_thr, p.F_thr) == (20.0, 40.0, 1e-4, 0.5)
    assert (p.L, p.z0, p.z_min, p.z_max) == (0.1, 0.079, 0.052, 0.143)


@pytest.mark.parametrize(
    "field, value",
    [("ms", 0.0), ("ms", -1.0), ("T", -5.0), ("ps", 9e4), ("zdot_thr", -1e-4), ("F_thr", -0.1),
     ("eta", 1.0), ("ms", float("nan")), ("L", 0.05)],
)
def test_invalid_values_name_field_and_value(field, value):
    with pytest.raises(ValueError) as err:
        PMAParams(**{field: value})
    assert field in str(err.value) and repr(value)[:4] in str(err.value)


def test_with_changes_rejects_unknown_names():
    with pytest.raises(ValueError, match="mass.*valid names"):
        PMAParams().with_changes(mass=1.0)


def test_array_fields():
    p = PMAParams(ms=np.array([0.5, 1.0]))
    assert p.a8 == pytest.approx(np.pi / 4 * 0.0145**2)
    with pytest.raises(ValueError, match="ms"):
        PMAParams(ms=np.array([0.5, -1.0]))
