"""Result objects: attributes named like the JSON fields, read-only, to_dict()/to_json()."""
import json
import math

import numpy as np
import pytest

import mpmplan
from mpmplan import Record, RecordList


def test_record_from_json_keeps_the_text_and_converts_the_fields():
    text = json.dumps({"a": [1.0, None, 3.0], "b": {"c": 2}, "k": [{"q": [1, 2]}, {"q": [3, 4]}],
                       "s": ["x", "y"], "n": None, "flag": True}, indent=2) + "\n"
    r = Record.from_json(text)
    assert r.to_json() == text
    assert r.to_dict() == json.loads(text)
    assert isinstance(r.a, np.ndarray) and math.isnan(r.a[1]) and r.a[2] == 3.0
    assert isinstance(r.b, Record) and r.b.c == 2 and r.b.to_dict() == {"c": 2}
    assert isinstance(r.k, RecordList) and len(r.k) == 2 and r.k[1].q.tolist() == [3, 4]
    assert r.k.q.shape == (2, 2) and r.k[:1].q.shape == (1, 2)
    assert r.s == ["x", "y"] and math.isnan(r.n) and r.flag is True
    assert set(r.keys()) == {"a", "b", "k", "s", "n", "flag"} and "a" in r and r["b"] is r.b


def test_records_are_read_only_snapshots(model):
    r = mpmplan.fk(model, [0, 0, 1.15, 1.15, 1.15])
    with pytest.raises(AttributeError, match="read-only"):
        r.pose = None
    d = r.to_dict()
    d["pose"][0] = 99.0
    assert r.to_dict()["pose"][0] != 99.0  # to_dict returns a copy
    with pytest.raises(AttributeError, match="no field 'posture'"):
        r.posture


def test_batch_records_to_dict_is_json_ready(model):
    q = np.tile([0, 0, 1.15, 1.15, 1.15], (2, 1))
    r = mpmplan.ik(model, np.array([[0, 0, 0.35], [0, 0, -0.5]]))
    d = r.to_dict()
    assert d["reachable"] == [True, False]
    assert d["delta"][1] == [None, None, None]  # NaN -> null, as the CLI writes non-finite numbers
    assert json.loads(r.to_json()) == d
    k = mpmplan.fk(model, q)
    assert k.to_dict()["singularity"] == ["none", "none"]
    assert np.array(k.to_dict()["jacobian"]).shape == (2, 4, 5)
