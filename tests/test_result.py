"""The Result record: one status type, flat stats, and a JSON form that round-trips."""

import json

import numpy as np
import pytest

from etop import EtopError, Result, generate
from etop.result import ERROR, OPTIMAL, Status


def test_status_is_one_type_and_reads_back_from_json():
    instance = generate("small", 0, num_targets=4)
    result = Result.from_plan(instance, "m", None, "optimal")
    assert result.status is Status.OPTIMAL is OPTIMAL
    data = json.loads(result.to_json())
    assert data["status"] == "optimal"
    assert Result.from_dict(data).status is Status.OPTIMAL


def test_unknown_status_is_refused():
    instance = generate("small", 0, num_targets=4)
    with pytest.raises(EtopError, match="unknown status 'done'"):
        Result.from_plan(instance, "m", None, "done")
    record = json.loads(Result.from_plan(instance, "m", None, ERROR).to_json())
    record["status"] = "finished"
    with pytest.raises(EtopError, match="unknown status 'finished'"):
        Result.from_dict(record)


def test_stats_hold_json_scalars_only():
    instance = generate("small", 0, num_targets=4)
    result = Result.from_plan(instance, "m", None, "feasible",
                              stats={"nodes": np.int64(3), "gap": np.float64(0.5), "ok": True,
                                     "proof": "enumeration", "bound": None})
    assert result.stats == {"nodes": 3, "gap": 0.5, "ok": True, "proof": "enumeration",
                            "bound": None}
    assert type(result.stats["nodes"]) is int
    with pytest.raises(EtopError, match=r"method 'm': stats\['routes'\] is a list"):
        Result.from_plan(instance, "m", None, "feasible", stats={"routes": [1, 2]})
