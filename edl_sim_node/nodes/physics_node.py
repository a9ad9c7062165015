"""Physics node: owns sim time, integrates the multibody model, publishes /clock, the truth
topics (at the recording rate, exactly the batch bag's messages) and one navigation frame per
flight-software frame; waits for every flight-software node's stamped answer of that frame
before integrating on (lockstep), and executes their commands.

    python -m edl_sim_node.nodes.physics_node --ros-args -p scenario:=FILE \
        -p config:=FSW_CONFIG.json -p out:=DIR [-p answer_timeout_s:=5.0]

On a silent node it stops after ``answer_timeout_s`` of wall time naming it; at the end it
writes DIR/summary.json and DIR/events.json (the batch keys) and reports on /edl/sim/done.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from msgs_config.ros.common import (
    NodeParameterError,
    declare,
    make_executor,
    msg_class,
    qos_profile,
    raw_stamp_ns,
    run,
)
from msgs_config.topics import DESCENT_FIELDS

if TYPE_CHECKING:
    from edl_sim_node.app.hda_plant import HdaPlant

NODE = "physics"
#: records the physics node may be ahead of the recorder (flow control)
RECORD_WINDOW = 20
#: where the engine command sits in a descent answer (msgs_config.topics.DESCENT_FIELDS)
_THRUST, _TORQUE = DESCENT_FIELDS.index("thrust_N"), DESCENT_FIELDS.index("torque_x_Nm")
ROLES = ("sequencer", "guidance", "controller")


class LockstepTimeoutError(RuntimeError):
    pass


class RemoteFlightSoftware:
    """What the mission analysis needs to know of the remote flight software."""

    def __init__(self, body: str) -> None:
        self.body = body
        self.miss_at_mortar_fire_m: float | None = None
        self.control: Any = None
        self.hda_plant: HdaPlant | None = None
        self.hda_enabled: bool | None = None


class _Rcs:
    def __init__(self, values: list[float]) -> None:
        self.propellant_kg = values[6]
        self.on_time_s = values[9:12]
        self.n_firings = [int(values[12])]


def _main() -> int:
    from dataclasses import replace as dc_replace

    import rclpy

    from edl_sim_node.app.analysis import MissionAnalysis, distance_to_target_m
    from edl_sim_node.app.batch import build_summary, drive
    from edl_sim_node.app.flight_loop import RadarUnit, apply_command, frame_start
    from edl_sim_node.app.hda_plant import HdaPlant
    from edl_sim_node.app.recording import BagRecorder, record_topics
    from edl_sim_node.dynamics.layout import EP_OMEGA
    from edl_sim_node.dynamics.model import compile_model
    from edl_sim_node.dynamics.simulator import SimulationError, Simulator
    from msgs_config.conversions import decode_named, decode_point_stamped, encode_named
    from msgs_config.scenario import ScenarioError, load_scenario
    from msgs_config.topics import (
        LIDAR_TRUTH_FIELDS,
        descent_topic,
        guidance_topic,
        lidar_points_topic,
        lidar_truth_topic,
        nav_topic,
        radar_truth_topic,
        radar_velocity_topic,
        rcs_topic,
        recorder_status_topic,
        selected_site_topic,
        sequencer_command_topic,
        sim_done_topic,
    )

    rclpy.init()
    node = rclpy.create_node(NODE)
    log = node.get_logger()
    scen = declare(node, "scenario", "", "scenario YAML")
    cfg_path = declare(node, "config", "", "flight-software config JSON (edl-sim sil writes it)")
    out = declare(node, "out", "", "output directory for summary.json / events.json")
    timeout = declare(node, "answer_timeout_s", 5.0, "wall-clock wait for a node's answer, s")
    discovery_timeout = declare(node, "discovery_timeout_s", 60.0, "wait for every node, s")
    end_time = declare(node, "end_time_s", 0.0, "stop the run at this sim time (0: scenario)")
    for name, val in (("scenario", scen), ("config", cfg_path), ("out", out)):
        if not val:
            raise NodeParameterError(f"parameter '{name}' is required")
    if not timeout > 0:
        raise NodeParameterError(f"parameter 'answer_timeout_s' must be > 0, got {timeout}")
    try:
        model = compile_model(load_scenario(scen), scen)
    except ScenarioError as exc:
        raise NodeParameterError(f"parameter 'scenario': {exc}") from None
    try:
        cfg = json.loads(Path(cfg_path).read_text())
    except (OSError, ValueError) as exc:
        raise NodeParameterError(f"parameter 'config': {cfg_path}: {exc}") from None
    sim = Simulator(model)
    body = cfg["vehicle_body"]
    dt = 1.0 / cfg["rates"]["controller_hz"]
    g_every = int(cfg["rates"]["guidance_every"])

    # publishers of every recorded topic, in the batch bag's order
    pubs = {s.name: node.create_publisher(msg_class(s.msgtype), s.name, qos_profile(s))
            for s in record_topics(model)}

    class Sink:
        def write(self, topic: str, t_ns: int, data: bytes) -> None:
            pubs[topic].publish(data)

        def close(self) -> None:
            pass

    recorder = BagRecorder(sim, None, sink=Sink())
    remote = RemoteFlightSoftware(body)
    plant = HdaPlant.build(sim)
    remote.hda_plant = plant
    remote.hda_enabled = bool(cfg["hda"]["enabled"]) if "hda" in cfg else None
    analysis = MissionAnalysis(sim, remote)  # type: ignore[arg-type]
    nav_spec = nav_topic()
    nav_pub = node.create_publisher(msg_class(nav_spec.msgtype), nav_spec.name,
                                    qos_profile(nav_spec))
    done_spec = sim_done_topic()
    done_pub = node.create_publisher(msg_class(done_spec.msgtype), done_spec.name,
                                     qos_profile(done_spec))
    answers: dict[str, dict[int, list[Any]]] = {
        r: {} for r in (*ROLES, "radar", "lidar", "hazard", "descent")}
    lidar_every = int(cfg.get("lidar", {}).get("every", 0))
    has_lidar = plant is not None and plant.lidar is not None and lidar_every > 0
    has_hda = "hda" in cfg and has_lidar
    has_descent = "descent" in cfg
    lt_spec = lidar_truth_topic()
    lt_pub = node.create_publisher(msg_class(lt_spec.msgtype), lt_spec.name,
                                   qos_profile(lt_spec))
    if has_lidar:
        lp = lidar_points_topic()

        def on_cloud(data: bytes) -> None:
            answers["lidar"][raw_stamp_ns(data)] = []

        node.create_subscription(msg_class(lp.msgtype), lp.name, on_cloud, qos_profile(lp),
                                 raw=True)
    if has_hda:
        st = selected_site_topic()

        def on_site(data: bytes) -> None:
            t_ns, _, xyz = decode_point_stamped(data)
            answers["hazard"][t_ns] = [float(x) for x in xyz]

        node.create_subscription(msg_class(st.msgtype), st.name, on_site, qos_profile(st),
                                 raw=True)
    relay: dict[str, Any] = {"site": (), "relayed": ()}
    radar_spec = model.scenario.sensors.radar
    radar_unit = RadarUnit(sim, radar_spec) if radar_spec is not None else None
    radar_every = int(cfg.get("radar", {}).get("every", 0))
    rt_spec = radar_truth_topic()
    rt_pub = node.create_publisher(msg_class(rt_spec.msgtype), rt_spec.name, qos_profile(rt_spec))
    if radar_unit is not None:
        rv = radar_velocity_topic()

        def on_radar(data: bytes) -> None:
            answers["radar"][raw_stamp_ns(data)] = []

        node.create_subscription(msg_class(rv.msgtype), rv.name, on_radar, qos_profile(rv),
                                 raw=True)

    def listen(role: str, spec: Any, keep_values: bool) -> None:
        def cb(data: bytes) -> None:
            t_ns, d = decode_named(data)
            answers[role][t_ns] = list(d.keys()) if not keep_values else list(d.values())
        node.create_subscription(msg_class(spec.msgtype), spec.name, cb, qos_profile(spec),
                                 raw=True)

    listen("sequencer", sequencer_command_topic(), False)
    listen("guidance", guidance_topic(), True)
    listen("controller", rcs_topic(), True)
    if has_descent:
        listen("descent", descent_topic(), True)
    # recorder flow control: the stamp of the last /clock it wrote (-1: not ready)
    rec_state = {"ready": False, "written_ns": -1}
    rs = recorder_status_topic()

    def on_recorder(data: bytes) -> None:
        t_ns, _ = decode_named(data)
        rec_state["ready"] = True
        rec_state["written_ns"] = max(int(rec_state["written_ns"]), t_ns)

    node.create_subscription(msg_class(rs.msgtype), rs.name, on_recorder, qos_profile(rs),
                             raw=True)
    ex = make_executor()
    ex.add_node(node)

    # discovery: every flight-software node subscribes to the navigation frames and publishes
    # its answer topic; the recorder subscribes to /clock
    t0 = time.monotonic()
    while True:
        missing = []
        if nav_pub.get_subscription_count() < 3:
            missing.append(f"navigation subscribers ({nav_pub.get_subscription_count()}/3)")
        for role, spec in (("sequencer", sequencer_command_topic()),
                           ("guidance", guidance_topic()), ("controller", rcs_topic())):
            if node.count_publishers(spec.name) < 1:
                missing.append(role)
        if pubs["/clock"].get_subscription_count() < 1 or not rec_state["ready"]:
            missing.append("recorder")
        if radar_unit is not None and rt_pub.get_subscription_count() < 1:
            missing.append("radar")
        if has_lidar and lt_pub.get_subscription_count() < 1:
            missing.append("lidar")
        if has_hda and node.count_publishers(selected_site_topic().name) < 1:
            missing.append("hazard")
        if has_descent and node.count_publishers(descent_topic().name) < 1:
            missing.append("controller (descent)")
        if not missing:
            break
        if time.monotonic() - t0 > discovery_timeout:
            raise LockstepTimeoutError(f"discovery: still waiting for {missing} after "
                                  f"{discovery_timeout:g} s")
        ex.spin_once(timeout_sec=0.05)
    log.info(f"all nodes discovered in {time.monotonic() - t0:.2f} s")
    # discovery is seen from this side first: give the other side 1 s to match our publishers
    # (VOLATILE messages sent before that are lost, the recorder's first records among them)
    t_settle = time.monotonic()
    while time.monotonic() - t_settle < 1.0:
        ex.spin_once(timeout_sec=0.05)
    log.info("starting")
    pending: list[tuple[str, float]] = []
    sim.listeners.append(lambda rec: pending.append((rec.name, rec.time_s)))
    frame = {"k": 0}
    cost = {"wait_s": 0.0, "publish_s": 0.0, "frames": 0}

    def exchange() -> None:
        k = frame["k"]
        frame["k"] += 1
        events = tuple(pending)
        pending.clear()
        start = frame_start(sim, cfg, plant, k, events)
        if start is None:
            return
        nb, nav = start
        if relay["site"]:
            nav = dc_replace(nav, site_E_m=relay["site"])
            if relay["site"] != relay["relayed"]:
                relay["relayed"] = relay["site"]
                analysis.note_site(nav.t_s, relay["site"], nb)
        t_ns = round(sim.t * 1e9)
        need = ["sequencer", "controller"] + (["guidance"] if k % g_every == 0 else [])
        if has_descent:
            need.append("descent")
        requests = []
        if plant is not None and plant.lidar is not None and plant.lidar_due(k, lidar_every):
            truth = plant.lidar.truth()
            requests.append((lt_pub, encode_named(t_ns, lt_spec.frame_id,
                                                  list(LIDAR_TRUTH_FIELDS), truth)))
            nav = dc_replace(nav, lidar_frame=True)
            need.append("lidar")
            if has_hda:
                need.append("hazard")
        if radar_unit is not None and radar_every and k % radar_every == 0 \
                and radar_unit.available():
            truth = radar_unit.truth()
            requests.append((rt_pub, encode_named(t_ns, rt_spec.frame_id,
                                                  [f"x{i}" for i in range(len(truth))], truth)))
            nav = dc_replace(nav, radar_frame=True)
            need.append("radar")
        names, values = nav.names_values()
        requests.append((nav_pub, encode_named(t_ns, nav_spec.frame_id, names, values)))
        for pub, msg in requests:
            pub.publish(msg)
        t_wait = time.monotonic()
        t_sent = t_wait
        cost["frames"] += 1
        while any(t_ns not in answers[r] for r in need):
            ex.spin_once(timeout_sec=0.01)
            if time.monotonic() - t_sent > 0.5:  # late: re-send (nodes answer each frame once)
                for pub, msg in requests:
                    pub.publish(msg)
                t_sent = time.monotonic()
            if time.monotonic() - t_wait > timeout:
                silent = [r for r in need if t_ns not in answers[r]]
                raise LockstepTimeoutError(f"no answer from {silent} for frame {k} "
                                      f"(t = {sim.t:.3f} s) within {timeout:g} s")
        cost["wait_s"] += time.monotonic() - t_wait
        for cmd in answers["sequencer"].pop(t_ns):
            apply_command(sim, cmd)
            if cmd == "mortar_fire_supersonic":
                remote.miss_at_mortar_fire_m = distance_to_target_m(
                    cfg["target"], nav.t_s, nav.r_N, float(model.ep[EP_OMEGA]))
        rcs = answers["controller"].pop(t_ns)
        if sim.status.get(body) == "free":
            sim.extM_B[sim.body_index(body)] = np.array(rcs[0:3])
        remote.control = _Rcs(rcs)
        answers["guidance"].pop(t_ns, None)
        answers["radar"].pop(t_ns, None)
        answers["lidar"].pop(t_ns, None)
        site = answers["hazard"].pop(t_ns, None)
        if site is not None and all(math.isfinite(x) for x in site):  # NaN: none selected yet
            relay["site"] = tuple(site)
        if has_descent:
            d = answers["descent"].pop(t_ns)
            if plant is not None and plant.engine is not None:
                plant.engine.apply(d[_THRUST], np.array(d[_TORQUE : _TORQUE + 3]))

    end = end_time if end_time > 0 else model.scenario.integration.end_time_s

    record_ns: list[int] = []

    def wait_for_recorder(t_ns: int, what: str) -> None:
        """Spin until the recorder has written the /clock of stamp >= t_ns (timeout names it)."""
        t0 = time.monotonic()
        while int(rec_state["written_ns"]) < t_ns:
            ex.spin_once(timeout_sec=0.01)
            if time.monotonic() - t0 > timeout:
                raise LockstepTimeoutError(f"no answer from ['recorder'] ({what}: it has "
                                           f"written up to t = {rec_state['written_ns'] * 1e-9:.3f}"
                                           f" s, needed {t_ns * 1e-9:.3f} s) within {timeout:g} s")

    def on_record() -> None:
        t0 = time.monotonic()
        outputs = recorder.record()
        record_ns.append(round(sim.t * 1e9))
        # flow control: stay at most RECORD_WINDOW records ahead of the bag, so a lagging
        # recorder (a burst after the flight software's last frame) never overflows the
        # reader queues and loses messages
        if len(record_ns) > RECORD_WINDOW:
            wait_for_recorder(record_ns[-1 - RECORD_WINDOW], "flow control")
        cost["publish_s"] += time.monotonic() - t0
        analysis.sample(outputs)
        ex.spin_once(timeout_sec=0.0)

    error = None
    wall0 = time.perf_counter()
    try:
        drive(sim, end, exchange, dt, on_record)
    except SimulationError as exc:
        error = str(exc)
    wall = time.perf_counter() - wall0
    summary = build_summary(sim, recorder, wall, error)
    summary.update(analysis.summary())
    summary["run"]["mode"] = "sil"
    n = max(1, int(cost["frames"]))
    summary["run"]["lockstep"] = {
        "frames": int(cost["frames"]),
        "wait_for_answers_ms_per_frame": 1e3 * cost["wait_s"] / n,
        "publish_truth_ms_per_frame": 1e3 * cost["publish_s"] / n,
        "rest_ms_per_frame": 1e3 * (wall - cost["wait_s"] - cost["publish_s"]) / n,
    }
    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    (outp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (outp / "events.json").write_text(json.dumps([e.as_dict() for e in sim.event_log],
                                                 indent=2) + "\n")
    if record_ns:
        try:  # the whole run is in the bag before the done message
            wait_for_recorder(record_ns[-1], "end of run")
        except LockstepTimeoutError as exc:
            log.error(str(exc))
            error = error or str(exc)
    done_pub.publish(encode_named(round(sim.t * 1e9), done_spec.frame_id, ["done"],
                                  [0.0 if error is None else 1.0]))
    t_end = time.monotonic()
    while time.monotonic() - t_end < 0.5:
        ex.spin_once(timeout_sec=0.05)
    log.info(f"run finished at t = {sim.t:.3f} s in {wall:.1f} s wall"
             + (f"; stopped: {error}" if error else ""))
    return 0 if error is None else 1


def main() -> None:
    run(NODE, _main)


if __name__ == "__main__":
    main()
