"""Flash-lidar node: at each lidar frame, ray-casts the scenario's DEM from the true pose the
physics node publishes (``/edl/hda/lidar/truth``) and publishes the frame's valid points in the
sensor frame (``/edl/hda/lidar/points``, sensor_msgs/PointCloud2), stamped with the frame.

    python -m sensors_hda.nodes.lidar_node --ros-args -p scenario:=FILE
"""

from __future__ import annotations

from msgs_config.conversions import decode_named
from msgs_config.ros.common import (
    NodeParameterError,
    declare,
    msg_class,
    qos_profile,
    run,
    spin,
)
from msgs_config.topics import lidar_points_topic, lidar_truth_topic

NODE = "lidar"


def _main() -> int:
    import rclpy

    from msgs_config.scenario import ScenarioError, load_scenario
    from sensors_hda.hda_messages import lidar_message
    from sensors_hda.lidar import FlashLidar
    from sensors_hda.terrain_spec import dem_from_spec, lidar_config_from_spec

    rclpy.init()
    node = rclpy.create_node(NODE)
    scen = declare(node, "scenario", "", "scenario YAML with sensors.lidar and terrain sections")
    if not scen:
        raise NodeParameterError("parameter 'scenario' is required")
    try:
        sc = load_scenario(scen)
        if sc.sensors.lidar is None or sc.terrain is None:
            raise NodeParameterError(f"parameter 'scenario': {scen} has no sensors.lidar / "
                                     "terrain section")
        dem = dem_from_spec(sc.terrain, sc.base_dir)
    except ScenarioError as exc:
        raise NodeParameterError(f"parameter 'scenario': {exc}") from None
    lidar = FlashLidar(lidar_config_from_spec(sc.sensors.lidar))
    spec = lidar_points_topic()
    pub = node.create_publisher(msg_class(spec.msgtype), spec.name, qos_profile(spec))
    last: dict[str, object] = {"t_ns": -1, "msg": b""}

    def on_truth(data: bytes) -> None:
        import numpy as np

        t_ns, d = decode_named(data)
        if t_ns < int(last["t_ns"]):  # type: ignore[call-overload]
            return
        if t_ns == last["t_ns"]:  # a re-sent request: the same frame again, no new noise draw
            pub.publish(last["msg"])
            return
        v = list(d.values())
        frame = lidar.frame(np.asarray(v[0:3]), np.asarray(v[3:12]).reshape(3, 3), dem)
        _, msg = lidar_message(t_ns, frame.points_S)
        last["t_ns"], last["msg"] = t_ns, msg
        pub.publish(msg)

    lt = lidar_truth_topic()
    node.create_subscription(msg_class(lt.msgtype), lt.name, on_truth, qos_profile(lt), raw=True)
    node.get_logger().info("lidar ready")
    return spin(node)


def main() -> None:
    run(NODE, _main)


if __name__ == "__main__":
    main()
