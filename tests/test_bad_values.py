"""Values that load but would make objectives overflow are refused at load time (issue 9)."""

from __future__ import annotations

import pytest

from taopdp.errors import InstanceError
from taopdp.instance import load_instance


@pytest.mark.parametrize("value", [1e308, 1e300, 1e14])
def test_huge_default_weight_is_refused(sioux_doc, write_json, value):
    sioux_doc["weights"] = {"default": value}
    with pytest.raises(InstanceError, match=r"instance.json: weights: values too large"):
        load_instance(write_json(sioux_doc))


def test_one_huge_edge_weight_is_refused(sioux_doc, write_json):
    eid = sioux_doc["network"]["edges"][0]["id"]
    sioux_doc["weights"] = {"default": 1.0, "edges": {eid: 1e308}}
    with pytest.raises(InstanceError, match=r"weights: values too large.*largest value 1e\+308"):
        load_instance(write_json(sioux_doc))


def test_huge_prize_is_refused(sioux_doc, write_json):
    sioux_doc["prizes"] = {"1": 1e308}
    with pytest.raises(InstanceError, match=r"prizes: values too large"):
        load_instance(write_json(sioux_doc))


def test_large_but_safe_weights_load(sioux_doc, write_json):
    sioux_doc["weights"] = {"default": 1e9}
    assert load_instance(write_json(sioux_doc)).weights[0] == 1e9
