"""Radar node: at each radar frame, measures the six beams from the true state the physics node
publishes (``/edl/sensors/radar/truth``) and publishes one ``sensor_msgs/Range`` per beam, then
the stamped velocity, all stamped with the frame.

    python -m sensors_hda.nodes.radar_node --ros-args -p scenario:=FILE
"""

from __future__ import annotations

import math
from typing import Any

from msgs_config.conversions import decode_named
from msgs_config.ros.common import (
    NodeParameterError,
    declare,
    msg_class,
    qos_profile,
    run,
    spin,
)
from msgs_config.topics import radar_topics, radar_truth_topic

NODE = "radar"


def _main() -> int:
    import rclpy

    from msgs_config.scenario import ScenarioError, load_scenario
    from sensors_hda.radar import DopplerRadar, RadarConfig, measure_from_truth
    from sensors_hda.radar_messages import radar_messages

    rclpy.init()
    node = rclpy.create_node(NODE)
    scen = declare(node, "scenario", "", "scenario YAML with a sensors.radar section")
    if not scen:
        raise NodeParameterError("parameter 'scenario' is required")
    try:
        spec = load_scenario(scen).sensors.radar
    except ScenarioError as exc:
        raise NodeParameterError(f"parameter 'scenario': {exc}") from None
    if spec is None:
        raise NodeParameterError(f"parameter 'scenario': {scen} has no sensors.radar section")
    radar = DopplerRadar(RadarConfig(
        off_axis_deg=tuple(spec.off_axis_deg), clock_deg=tuple(spec.clock_deg),
        max_range_m=spec.max_range_m, range_sigma_frac=spec.range_sigma_frac,
        velocity_sigma_mps=spec.velocity_sigma_mps, seed=spec.seed))
    pubs = {s.name: node.create_publisher(msg_class(s.msgtype), s.name, qos_profile(s))
            for s in radar_topics(len(spec.off_axis_deg))}
    fov = math.radians(spec.field_of_view_deg)

    last: dict[str, Any] = {"t_ns": -1, "msgs": []}

    def on_truth(data: bytes) -> None:
        t_ns, d = decode_named(data)
        if t_ns < last["t_ns"]:
            return
        if t_ns == last["t_ns"]:  # a re-sent request: the same answer again, no new noise draw
            for topic, msg in last["msgs"]:
                pubs[topic].publish(msg)
            return
        truth = list(d.values())
        m = measure_from_truth(radar, truth)
        msgs = radar_messages(t_ns, m, powered=truth[11] > 0.5, max_range_m=spec.max_range_m,
                              field_of_view_rad=fov)
        last["t_ns"], last["msgs"] = t_ns, msgs
        for topic, msg in msgs:
            pubs[topic].publish(msg)

    rt = radar_truth_topic()
    node.create_subscription(msg_class(rt.msgtype), rt.name, on_truth, qos_profile(rt), raw=True)
    node.get_logger().info("radar ready")
    return spin(node)


def main() -> None:
    run(NODE, _main)


if __name__ == "__main__":
    main()
