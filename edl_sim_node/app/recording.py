"""Record a running Simulator into a rosbag2 (MCAP) bag through the msgs_config topic map.

The same topic names, types and message bytes are used by the SIL recorder, so batch and SIL bags
are comparable message by message. Sim time ``t`` (s) is stamped as ``round(t * 1e9)`` ns.
Odometry pose / twist are those of each body's reference point (origin of its frame B), which
stays continuous when its composite c.g. moves at a separation.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from edl_sim_node.app.flight_loop import FlightSoftware
from edl_sim_node.dynamics.model import Model
from edl_sim_node.dynamics.simulator import EventRecord, Simulator
from msgs_config.bag import BagWriter
from msgs_config.conversions import (
    encode_clock,
    encode_events,
    encode_flight,
    encode_named,
    encode_odometry,
    encode_tension,
)
from msgs_config.topics import (
    GUIDANCE_FIELDS,
    RCS_FIELDS,
    TopicSpec,
    body_flight_topic,
    body_state_topic,
    clock_topic,
    events_topic,
    guidance_topic,
    line_tension_topic,
    nav_topic,
    rcs_topic,
    scenario_record_topics,
)


class MessageSink(Protocol):
    """Where recorded messages go: a bag writer (batch) or ROS publishers (SIL physics node)."""

    def write(self, topic: str, t_ns: int, data: bytes) -> None: ...

    def close(self) -> None: ...


def record_topics(model: Model) -> list[TopicSpec]:
    """Every topic of a run's bag, in order: truth topics, then the flight-software topics when
    the scenario has flight software. Batch and SIL bags have exactly these."""
    return scenario_record_topics(model.scenario)


def bag_custom_data(model: Model) -> dict[str, str]:
    """metadata.yaml ``custom_data`` of a run's bag: the scenario name, ``lines`` (JSON
    ``{line: [body_a, body_b]}``: the bag tools draw each line between its bodies) and, with
    terrain, the key ``terrain``: JSON ``{"spec": <scenario terrain section>, "base_dir":
    <where a DEM file path is resolved>, "site_frame": <SiteFrame.as_dict()>}`` so that the
    bag tools can rebuild the DEM (deterministic) and place the run in the site frame."""
    import json

    sc = model.scenario
    out = {"scenario": sc.name,
           "lines": json.dumps({ln.name: [ln.a.body, ln.b.body] for ln in sc.lines})}
    if sc.terrain is not None:
        from edl_sim_node.app.hda_plant import site_frame_from_scenario
        from edl_sim_node.dynamics.layout import EP_OMEGA

        site = site_frame_from_scenario(sc, float(model.ep[EP_OMEGA]))
        out["terrain"] = json.dumps({"spec": sc.terrain.model_dump(), "base_dir": sc.base_dir,
                                     "site_frame": site.as_dict()})
    return out


def ns(t_s: float) -> int:
    """Sim time in integer nanoseconds."""
    return round(t_s * 1e9)


class BagRecorder:
    """Writes body states, flight data, line tensions, events and /clock of a Simulator."""

    def __init__(self, sim: Simulator, path: Path | None, *,
                 custom_data: dict[str, str] | None = None, fsw: FlightSoftware | None = None,
                 sink: MessageSink | None = None):
        self.sim = sim
        self.fsw = fsw
        m = sim.model
        self.body_names = [b.name for b in m.bodies]
        self.line_names = list(m.line_names)
        topics = record_topics(m)
        if sink is not None:
            self.writer: MessageSink = sink
        else:
            assert path is not None
            self.writer = BagWriter(path, topics, custom_data=custom_data)
        self._odom = [body_state_topic(b).name for b in self.body_names]
        self._flight = [body_flight_topic(b).name for b in self.body_names]
        self._tension = [line_tension_topic(n).name for n in self.line_names]
        self._clock = clock_topic().name
        self._events = events_topic().name
        # events that fired while the simulator was built (t = 0) are recorded too
        self._pending: list[EventRecord] = list(sim.event_log)
        sim.listeners.append(self._pending.append)
        if fsw is not None and fsw.radar is not None:
            fsw.radar_listeners.append(self._record_radar)
        if fsw is not None:
            fsw.frame_listeners.append(self._record_frame)
            fsw.lidar_listeners.append(self._record_lidar)
            fsw.hda_listeners.append(self._record_hda)
            fsw.descent_listeners.append(self._record_descent)
        self._maps_written = 0
        self.samples = 0

    def record(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Write one frame at the simulator's current time; returns the outputs."""
        sim = self.sim
        t_ns = ns(sim.t)
        w = self.writer
        if self._pending:
            evs = [{"name": e.name, "time_s": e.time_s, "message": e.trigger,
                    "values": {k: v for k, v in e.state.items()}} for e in self._pending]
            w.write(self._events, ns(self._pending[0].time_s), encode_events(
                ns(self._pending[0].time_s), evs))
            self._pending.clear()
        w.write(self._clock, t_ns, encode_clock(t_ns))
        flight, tension, geom = sim.outputs()
        for i, name in enumerate(self.body_names):
            st = sim.status[name]
            if st == "retired":
                continue
            r, v, q, om = sim.reference_state(name)
            w.write(self._odom[i], t_ns, encode_odometry(t_ns, name, r, v, q, om))
            if st == "free":
                w.write(self._flight[i], t_ns, encode_flight(t_ns, name, flight[i]))
        for j, name in enumerate(self.line_names):
            w.write(self._tension[j], t_ns, encode_tension(t_ns, name, tension[j]))
        self.samples += 1
        return flight, tension, geom

    def _record_frame(self, t_ns: int, nav: object, guidance: list[float] | None,
                      rcs: list[float]) -> None:
        """Flight-software traffic of one frame, as the SIL nodes publish it: the navigation
        frame, the guidance output on guidance frames, the controller output."""
        from gnc_nodes.fsw import NavFrame

        assert isinstance(nav, NavFrame)
        ns_, vs_ = nav.names_values()
        nt, gt, rt = nav_topic(), guidance_topic(), rcs_topic()
        self.writer.write(nt.name, t_ns, encode_named(t_ns, nt.frame_id, ns_, vs_))
        if guidance is not None:
            self.writer.write(gt.name, t_ns, encode_named(t_ns, gt.frame_id, GUIDANCE_FIELDS,
                                                          guidance))
        self.writer.write(rt.name, t_ns, encode_named(t_ns, rt.frame_id, RCS_FIELDS, rcs))

    def _record_radar(self, t_ns: int, m: object, powered: bool) -> None:
        import math

        from sensors_hda.radar_messages import radar_messages

        spec = self.sim.model.scenario.sensors.radar
        assert spec is not None
        for topic, data in radar_messages(t_ns, m, powered=powered,  # type: ignore[arg-type]
                                          max_range_m=spec.max_range_m,
                                          field_of_view_rad=math.radians(spec.field_of_view_deg)):
            self.writer.write(topic, t_ns, data)

    def _record_lidar(self, t_ns: int, points_S: np.ndarray) -> None:
        from sensors_hda.hda_messages import lidar_message

        self.writer.write(*_at(lidar_message(t_ns, points_S), t_ns))

    def _record_hda(self, t_ns: int, hda: object, site: tuple[float, ...]) -> None:
        """After a lidar frame: the safety map if a selection ran, then the current site."""
        from sensors_hda.hda import HdaTask
        from sensors_hda.hda_messages import hda_frame_messages

        assert isinstance(hda, HdaTask)
        for topic, data in hda_frame_messages(t_ns, hda, site, self._maps_written):
            self.writer.write(topic, t_ns, data)
        self._maps_written = len(hda.selections)

    def _record_descent(self, t_ns: int, cmd: object) -> None:
        from msgs_config.topics import DESCENT_FIELDS, descent_topic

        spec = descent_topic()
        self.writer.write(spec.name, t_ns, encode_named(t_ns, spec.frame_id, DESCENT_FIELDS,
                                                        cmd.values()))  # type: ignore[attr-defined]

    def close(self) -> None:
        self.writer.close()


def _at(msg: tuple[str, bytes], t_ns: int) -> tuple[str, int, bytes]:
    return msg[0], t_ns, msg[1]
