"""Radar node: at each radar frame, measures the six beams from the true state the physics node
publishes (``/edl/sensors/radar/truth``) and publishes one ``sensor_msgs/Range`` per beam, then
the stamped velocity, all stamped with the frame.

    python -m sensors_hda.nodes.radar_node --ros-args -p scenario:=FILE
"""

from __future__ import annotations

import math

from msgs_config.ros.common import run, spin
from msgs_config.topics import radar_topics, radar_truth_topic

NODE = "radar"


def _main() -> int:
    import rclpy

    from sensors_hda.nodes.common import answer_truth, scenario_parameter
    from sensors_hda.radar import DopplerRadar, RadarConfig, measure_from_truth
    from sensors_hda.radar_messages import radar_messages

    rclpy.init()
    node = rclpy.create_node(NODE)
    sc = scenario_parameter(node, "a sensors.radar section", lambda s: s.sensors.radar is not None)
    spec = sc.sensors.radar
    assert spec is not None
    radar = DopplerRadar(RadarConfig(
        off_axis_deg=tuple(spec.off_axis_deg), clock_deg=tuple(spec.clock_deg),
        max_range_m=spec.max_range_m, range_sigma_frac=spec.range_sigma_frac,
        velocity_sigma_mps=spec.velocity_sigma_mps, seed=spec.seed))
    fov = math.radians(spec.field_of_view_deg)

    def measure(t_ns: int, truth: list[float]) -> list[tuple[str, bytes]]:
        m = measure_from_truth(radar, truth)
        return radar_messages(t_ns, m, powered=truth[11] > 0.5, max_range_m=spec.max_range_m,
                              field_of_view_rad=fov)

    answer_truth(node, radar_truth_topic(), radar_topics(len(spec.off_axis_deg)), measure)
    node.get_logger().info("radar ready")
    return spin(node)


def main() -> None:
    run(NODE, _main)


if __name__ == "__main__":
    main()
