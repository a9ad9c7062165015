"""Recorder node: subscribes raw to every topic of a run and writes the rosbag2 (MCAP) bag with
rosbags, stamping each message with its own header stamp (sim-time ns).

    python -m msgs_config.ros.recorder_node --ros-args -p scenario:=FILE -p bag:=DIR

The bag is finalised when the physics node reports the end of the run (``/edl/sim/done``),
on SIGINT / SIGTERM, or on any error: what was received is never lost.
"""

from __future__ import annotations

import time
from pathlib import Path

from msgs_config.ros.common import (
    NodeParameterError,
    declare,
    make_executor,
    msg_class,
    qos_profile,
    raw_stamp_ns,
    run,
)
from msgs_config.topics import scenario_record_topics, sim_done_topic

NODE = "recorder"


def main() -> None:
    run(NODE, _main)


def _main() -> int:
    import rclpy

    from msgs_config.bag import BagWriter
    from msgs_config.scenario import ScenarioError, load_scenario

    rclpy.init()
    node = rclpy.create_node(NODE)
    scen = declare(node, "scenario", "", "scenario YAML of the run (topic list)")
    bag = declare(node, "bag", "", "output bag directory (must not exist)")
    custom_path = declare(node, "custom_data", "", "JSON file of extra metadata custom_data")
    if not scen:
        raise NodeParameterError("parameter 'scenario' is required (a scenario YAML path)")
    if not bag:
        raise NodeParameterError("parameter 'bag' is required (the output bag directory)")
    if Path(bag).exists():
        raise NodeParameterError(f"parameter 'bag': {bag} already exists")
    try:
        sc = load_scenario(scen)
    except ScenarioError as exc:
        raise NodeParameterError(f"parameter 'scenario': {exc}") from None
    topics = scenario_record_topics(sc)
    custom = {"scenario": sc.name, "mode": "sil"}
    if custom_path:
        import json

        try:
            loaded = json.loads(Path(custom_path).read_text())
        except (OSError, ValueError) as exc:
            raise NodeParameterError(f"parameter 'custom_data': {custom_path}: {exc}") from None
        if not isinstance(loaded, dict) or not all(isinstance(v, str) for v in loaded.values()):
            raise NodeParameterError(f"parameter 'custom_data': {custom_path}: expected a JSON "
                                     "object of strings")
        custom.update(loaded)
    writer = BagWriter(Path(bag), topics, custom_data=custom)
    done: list[float] = []
    subs = []
    try:
        for spec in topics:
            def cb(data: bytes, name: str = spec.name) -> None:
                writer.write(name, raw_stamp_ns(data), data)

            subs.append(node.create_subscription(msg_class(spec.msgtype), spec.name, cb,
                                                 qos_profile(spec), raw=True))
        d = sim_done_topic()
        subs.append(node.create_subscription(msg_class(d.msgtype), d.name,
                                             lambda _m: done.append(time.monotonic()),
                                             qos_profile(d), raw=True))
        ex = make_executor()
        ex.add_node(node)
        node.get_logger().info(f"recording {len(topics)} topics to {bag}")
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
            if done and time.monotonic() - done[0] > 1.0:  # drain what is still in flight
                break
    finally:
        writer.close()
        node.get_logger().info(f"bag closed: {bag}")
    return 0


if __name__ == "__main__":
    main()
