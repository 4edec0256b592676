"""The station's drawing view of a sample log agrees with the recorded run's metrics."""

import json
import re
from pathlib import Path

from station.plugins import PluginHost
from station.sources import LogSource

LOGS = Path(__file__).resolve().parents[1] / "logs"


def test_drawing_plugin_matches_metrics_on_the_circle_sample():
    host = PluginHost.create(["drawing"])
    with LogSource(LOGS / "circle.mcap", topics=host.topics) as source:
        for message in source:
            host.dispatch(message)
    text = host.render("drawing").text
    metrics = json.loads((LOGS / "circle.metrics.json").read_text())["drawing"]
    assert "demonstrated (true wrist): 95 points, class circle" in text
    assert "class circle" in text.split("drawn by the robot")[1]
    shape = float(re.search(r"shape error ([0-9.]+)", text).group(1))
    assert abs(shape - metrics["shape_error"]) < 1e-3
