"""Instances whose numbers are finite but whose distances or flight times are not."""

import json
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import etop
from etop import EtopError


@pytest.mark.parametrize(("x", "speed", "message"), [
    ([1e300, -1e300], 1.0, "coordinates span 2e\\+300 map units: distances overflow"),
    ([1e200, 0.0], 1.0, "distances overflow"),
    ([1e100, 0.0], 1e-300, "slowest speed is 1e-300: flight times overflow"),
])
def test_overflowing_scales_are_refused(x, speed, message):
    with pytest.raises(EtopError, match=message):
        etop.Instance("far", (0.0, 0.0), x, [0.0, 0.0], [1, 1], [0, 0], [speed], 10.0)


@given(st.floats(-1e150, 1e150), st.floats(-1e150, 1e150), st.floats(1e-3, 1e3))
def test_accepted_instances_have_finite_travel_times(x, y, speed):
    instance = etop.Instance("ok", (0.0, 0.0), [x, -x], [y, -y], [1, 1], [0, 0], [speed], 1.0)
    assert bool(np.isfinite(instance.class_travel_time).all())


def test_the_cli_refuses_an_overflowing_instance_file_in_one_line(tmp_path):
    data = etop.io.instance_to_dict(etop.generate("small", 0, num_targets=2))
    data["targets"][0]["x"] = 1e300
    path = tmp_path / "far.json"
    path.write_text(json.dumps(data))
    result = subprocess.run(
        [sys.executable, "-c", "import sys; from etop.cli import main; sys.exit(main())",
         "show", str(path)], capture_output=True, text=True, cwd=tempfile.gettempdir(),
        timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "distances overflow" in result.stderr
