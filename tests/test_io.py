"""Plant and controller files: formats, round trips, malformed inputs (lmi_codesign.io)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io
from scipy.io.matlab import MatlabObject

from lmi_codesign import compleib
from lmi_codesign.errors import ChannelError, InputFormatError
from lmi_codesign.io import (controller_from_dict, plant_from_dict, read_controller, read_plant,
                             write_controller, write_plant)
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System

AC15 = compleib.load("AC15")
HIFOO_KEYS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


def _hifoo(plant: Plant) -> dict:
    return {k: np.asarray(getattr(plant, k)).tolist() for k in HIFOO_KEYS}


def _same_plant(p: Plant, q: Plant) -> None:
    for k in HIFOO_KEYS:
        assert np.array_equal(getattr(p, k), getattr(q, k)), k


def test_hifoo_json_fields_and_names(tmp_path):
    d = _hifoo(AC15)
    del d["D22"]  # optional, zero if absent
    d.update(w=["gust", "w2", "w3", "w4"], metadata={"extra_note": "kept"})
    (tmp_path / "p.json").write_text(json.dumps(d))
    p = read_plant(tmp_path / "p.json")
    _same_plant(p, AC15)
    assert p.w[0] == "gust" and p.metadata["extra_note"] == "kept" and p.name == "p"
    # a free-form field outside 'metadata' is refused, naming it and the allowed fields
    d = {**_hifoo(AC15), "extra_note": "kept"}
    (tmp_path / "q.json").write_text(json.dumps(d))
    with pytest.raises(InputFormatError, match=r"unknown field\(s\) \['extra_note'\].*'D22'"):
        read_plant(tmp_path / "q.json")


def test_compleib_spelling_B_C():
    d = _hifoo(AC15)
    d["B"], d["C"] = d.pop("B2"), d.pop("C2")
    _same_plant(plant_from_dict(d), AC15)


def test_ssdata_form_with_partition_sizes():
    s = AC15.system
    d = {"A": s.A.tolist(), "B": s.B.tolist(), "C": s.C.tolist(), "D": s.D.tolist(), "nw": 4,
         "nu": 2, "nz": 6, "ny": 3}
    _same_plant(plant_from_dict(d), AC15)
    d["nu"] = 3
    with pytest.raises(InputFormatError, match="partition sizes"):
        plant_from_dict(d)
    del d["ny"]
    with pytest.raises(InputFormatError, match="missing"):
        plant_from_dict(d)


def test_json_round_trip_with_parameters(tmp_path):
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    sysm = System(A, np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.5]]),
                  np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.zeros((3, 3)),
                  ["w", "u", "wd"], ["z", "y", "zd"], name="param")
    p = Plant(sysm, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",),
              (PlantParameter("mass", 2.0, 0.5, ("wd",), ("zd",), "kg"),))
    write_plant(p, tmp_path / "p.json")
    q = read_plant(tmp_path / "p.json")
    assert q.parameters[0].name == "mass" and q.parameters[0].unit == "kg"
    assert np.array_equal(q.system.B, p.system.B) and q.w_delta == ("wd",)


def test_mat_round_trip_plant_and_controller(tmp_path):
    write_plant(AC15, tmp_path / "p.mat")
    q = read_plant(tmp_path / "p.mat")
    _same_plant(q, AC15)
    assert q.y == AC15.y
    K = System([[-1.0]], [[1.0, 0.0, 2.0]], [[0.5], [0.25]], np.zeros((2, 3)), AC15.y, AC15.u,
               name="K")
    write_controller(K, tmp_path / "k.mat")
    K2 = read_controller(tmp_path / "k.mat", AC15)
    for a, b in zip((K.A, K.B, K.C, K.D), (K2.A, K2.B, K2.C, K2.D)):
        assert np.array_equal(a, b)
    assert K2.inputs == K.inputs and K2.outputs == K.outputs


def test_mat_single_struct_variable(tmp_path):
    # MATLAB: P = struct('A', ..., 'B1', ...); save('p.mat', 'P')
    scipy.io.savemat(tmp_path / "p.mat", {"P": {k: np.asarray(getattr(AC15, k))
                                                 for k in HIFOO_KEYS}})
    _same_plant(read_plant(tmp_path / "p.mat"), AC15)


def test_static_gain_controller_d_only(tmp_path):
    (tmp_path / "k.json").write_text(json.dumps({"d": [[1, 2, 3], [4, 5, 6]]}))
    K = read_controller(tmp_path / "k.json", AC15)
    assert K.n_states == 0 and K.inputs == AC15.y and K.outputs == AC15.u
    with pytest.raises(InputFormatError, match="columns"):
        controller_from_dict({"d": [[1, 2], [3, 4]]}, AC15)
    with pytest.raises(InputFormatError, match="missing field 'd'"):
        controller_from_dict({"a": [[1.0]]}, AC15)


def test_controller_with_states_but_no_b_is_a_format_error():
    # was a KeyError before the fix
    with pytest.raises(InputFormatError, match="'b' or 'c' is missing"):
        controller_from_dict({"a": [[-1.0]], "c": [[1.0]], "d": [[0.0]]})


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_entries(bad):
    d = _hifoo(AC15)
    d["A"][0][0] = bad
    with pytest.raises(InputFormatError, match="non-finite"):
        plant_from_dict(d)
    with pytest.raises(InputFormatError, match="non-finite"):
        controller_from_dict({"d": [[bad, 0, 0], [0, 0, 0]]}, AC15)


def test_nan_literal_in_json_file(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(_hifoo(AC15)).replace("-0.037", "NaN", 1))
    with pytest.raises(InputFormatError, match="non-finite"):
        read_plant(tmp_path / "p.json")


def test_wrong_shapes_name_the_block():
    d = _hifoo(AC15)
    d["B1"] = d["B1"][:3]
    with pytest.raises(InputFormatError, match="B1"):
        plant_from_dict(d)
    d = _hifoo(AC15)
    d["D12"] = [[0.0]]
    with pytest.raises(InputFormatError, match="D12"):
        plant_from_dict(d)


def test_non_square_A():
    d = _hifoo(AC15)
    d["A"] = [row[:3] for row in d["A"]]
    with pytest.raises(InputFormatError, match="square"):
        plant_from_dict(d)
    with pytest.raises(InputFormatError, match="square"):
        controller_from_dict({"a": [[1.0, 2.0]], "b": [[1.0]], "c": [[1.0]], "d": [[0.0]]})


def test_missing_channels():
    d = _hifoo(AC15)
    del d["C1"], d["D11"], d["D12"]
    with pytest.raises(InputFormatError, match="not a plant"):
        plant_from_dict(d)
    d = _hifoo(AC15)
    del d["B2"]
    with pytest.raises(InputFormatError, match="B2"):
        plant_from_dict(d)


def test_empty_channels():
    d = _hifoo(AC15)
    d["B2"] = np.zeros((4, 0)).tolist()
    d["D12"] = np.zeros((6, 0)).tolist()
    d["D22"] = np.zeros((3, 0)).tolist()
    with pytest.raises(InputFormatError, match="empty control"):
        plant_from_dict(d)
    d = _hifoo(AC15)
    d["B1"] = np.zeros((4, 0)).tolist()
    d["D11"] = np.zeros((6, 0)).tolist()
    d["D21"] = np.zeros((3, 0)).tolist()
    with pytest.raises((InputFormatError, ChannelError), match="disturbance"):
        plant_from_dict(d)


@pytest.mark.parametrize("key,value", [("Ts", 0.01), ("dt", 1.0), ("Ts", -1.0)])
def test_discrete_time_flag(key, value):
    d = _hifoo(AC15)
    d[key] = value
    with pytest.raises(InputFormatError, match="discrete-time"):
        plant_from_dict(d)
    with pytest.raises(InputFormatError, match="discrete-time"):
        controller_from_dict({"d": [[0, 0, 0], [0, 0, 0]], key: value}, AC15)
    d[key] = 0.0
    _same_plant(plant_from_dict(d), AC15)


def test_discrete_flag_in_mat_file(tmp_path):
    fields = {k: np.asarray(getattr(AC15, k)) for k in HIFOO_KEYS}
    fields["Ts"] = 0.1
    scipy.io.savemat(tmp_path / "p.mat", fields)
    with pytest.raises(InputFormatError, match="discrete-time"):
        read_plant(tmp_path / "p.mat")


def test_matlab_object_gives_save_advice(tmp_path):
    arr = np.zeros((1, 1), dtype=[("A", object), ("B", object)])
    arr[0, 0]["A"] = np.eye(2)
    arr[0, 0]["B"] = np.ones((2, 1))
    scipy.io.savemat(tmp_path / "obj.mat", {"P": MatlabObject(arr, "ss")})
    with pytest.raises(InputFormatError, match="MATLAB object.*ssdata.*save"):
        read_plant(tmp_path / "obj.mat")


def test_matlab_opaque_object_gives_save_advice(tmp_path, monkeypatch):
    # scipy cannot write classdef (MCOS) objects; emulate what loadmat returns for one
    from scipy.io.matlab import MatlabOpaque

    (tmp_path / "ss.mat").write_bytes(b"placeholder")
    opaque = MatlabOpaque(np.zeros(1, dtype=[("s0", "O"), ("s1", "O"), ("s2", "O"),
                                               ("arr", "O")]))
    monkeypatch.setattr(scipy.io, "loadmat", lambda *a, **k: {"__header__": b"", "sys": opaque})
    with pytest.raises(InputFormatError, match="MATLAB object"):
        read_plant(tmp_path / "ss.mat")


def test_unreadable_files(tmp_path):
    with pytest.raises(InputFormatError, match="no such file"):
        read_plant(tmp_path / "none.json")
    (tmp_path / "p.txt").write_text("{}")
    with pytest.raises(InputFormatError, match="suffix"):
        read_plant(tmp_path / "p.txt")
    (tmp_path / "p.json").write_text("{not json")
    with pytest.raises(InputFormatError, match="not valid JSON"):
        read_plant(tmp_path / "p.json")
    (tmp_path / "l.json").write_text("[1, 2]")
    with pytest.raises(InputFormatError, match="JSON object"):
        read_plant(tmp_path / "l.json")
    (tmp_path / "c.mat").write_bytes(b"this is not a MAT file at all" * 10)
    with pytest.raises(InputFormatError, match="MAT"):
        read_plant(tmp_path / "c.mat")


def test_complex_and_non_numeric_entries():
    d = _hifoo(AC15)
    d["A"] = "abc"
    with pytest.raises(InputFormatError, match="numeric"):
        plant_from_dict(d)
    with pytest.raises(InputFormatError, match="complex"):
        controller_from_dict({"d": np.array([[1j, 0, 0], [0, 0, 0]])}, AC15)
