"""The batched-info helpers on a hand-made gymnasium-style info."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from pma_gym.envs.batch_info import merge_info, scatter_info, take_info


def _info():
    true = np.ones(3, dtype=bool)
    return {
        "t": np.array([0.1, 0.2, 0.3]), "_t": true,
        "scenario": np.array(["a", "b", "c"], dtype=object), "_scenario": true,
        "params": {"ms": np.array([1.0, 2.0, 3.0]), "_ms": true}, "_params": true,
        "termination_reason": np.array([None, "joint_straight", None], dtype=object),
        "_termination_reason": np.array([False, True, False]),
    }


def test_take_then_scatter_keeps_the_rows_and_masks_the_rest() -> None:
    ix = np.array([1])
    sub = take_info(_info(), ix)
    assert sub["t"].tolist() == [0.2] and sub["params"]["ms"].tolist() == [2.0]
    full = scatter_info(sub, ix, 3)
    assert full["t"].tolist() == [0.0, 0.2, 0.0] and full["_t"].tolist() == [False, True, False]
    assert full["scenario"].tolist() == [None, "b", None]
    assert full["params"]["ms"].tolist() == [0.0, 2.0, 0.0]
    assert full["_params"].tolist() == [False, True, False]
    assert full["termination_reason"].tolist() == [None, "joint_straight", None]


def test_merge_replaces_the_reset_rows_and_clears_their_termination() -> None:
    info = _info()
    ix = np.array([1])
    reset = {"t": np.array([0.0]), "_t": np.array([True]), "scenario": np.array(["d"], dtype=object),
             "_scenario": np.array([True]), "params": {"ms": np.array([9.0]), "_ms": np.array([True])},
             "_params": np.array([True])}
    out = merge_info(info, reset, ix, 3)
    assert out["t"].tolist() == [0.1, 0.0, 0.3] and out["scenario"].tolist() == ["a", "d", "c"]
    assert out["params"]["ms"].tolist() == [1.0, 9.0, 3.0]
    assert out["termination_reason"].tolist() == [None, None, None]
    assert not out["_termination_reason"].any()
    assert info["t"].tolist() == [0.1, 0.2, 0.3]  # the input is left as it was


def test_a_namedtuple_of_arrays_is_taken_and_spread_field_by_field() -> None:
    cols = namedtuple("cols", "ms L")
    info = {"plant_params": cols(np.array([1.0, 2.0, 3.0]), np.array([0.3, 0.3, 0.4])),
            "_plant_params": np.ones(3, dtype=bool)}
    sub = take_info(info, np.array([2]))
    assert sub["plant_params"].ms.tolist() == [3.0] and sub["plant_params"].L.tolist() == [0.4]
    spread = scatter_info(sub, np.array([2]), 3)
    assert spread["plant_params"].ms.tolist() == [0.0, 0.0, 3.0]
    assert spread["_plant_params"].tolist() == [False, False, True]
    reset = {"plant_params": cols(np.array([9.0]), np.array([0.5])), "_plant_params": np.ones(1, dtype=bool)}
    merged = merge_info(info, reset, np.array([1]), 3)
    assert merged["plant_params"].ms.tolist() == [1.0, 9.0, 3.0] and merged["plant_params"].L[1] == 0.5
    assert info["plant_params"].ms[1] == 2.0 and not merged["plant_params"].ms.flags.writeable
