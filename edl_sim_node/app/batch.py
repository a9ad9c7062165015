"""Batch (in-process, no ROS) runner: scenario -> Simulator -> bag + summary.json."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from edl_sim_node.app.analysis import MissionAnalysis
from edl_sim_node.app.flight_loop import FlightSoftware
from edl_sim_node.app.recording import BagRecorder, bag_custom_data
from edl_sim_node.dynamics.layout import FO_AIRSPEED, FO_ALT_AGL, FO_MACH
from edl_sim_node.dynamics.model import Model
from edl_sim_node.dynamics.simulator import SimulationError, Simulator


@dataclass
class RunResult:
    summary: dict[str, Any]
    sim: Simulator
    error: str | None = None
    interrupted: bool = False
    series: dict[str, list[float]] = field(default_factory=dict)


def run_model(
    model: Model,
    out_dir: Path | None,
    *,
    progress: bool = False,
    integrator: str = "rk4",
) -> RunResult:
    """Run a compiled model to its end; write ``out_dir/bag`` and ``out_dir/summary.json``.

    The bag is finalised whatever happens (an exception, a diverging state, Ctrl-C): the data
    recorded up to that moment is kept and the summary says why the run stopped.
    """
    sim = Simulator(model, integrator=integrator)
    sc = model.scenario
    fsw = FlightSoftware(sim, sc.flight_software) if sc.flight_software is not None else None
    recorder = None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        if fsw is not None:  # what `edl-sim replay --check` feeds the nodes
            (out_dir / "fsw_config.json").write_text(json.dumps(fsw.config_dict))
        recorder = BagRecorder(sim, out_dir / "bag", custom_data=bag_custom_data(model),
                               fsw=fsw)
    analysis = MissionAnalysis(sim, fsw)
    if fsw is not None:
        fsw.site_listeners.append(analysis.note_site)
    end = sc.integration.end_time_s
    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=end, unit="sim s", desc=sc.name, file=sys.stderr,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    error: str | None = None
    interrupted = False
    wall0 = time.perf_counter()
    def on_record() -> None:
        analysis.sample(recorder.record() if recorder is not None else None)
        if bar is not None:
            bar.n = min(end, sim.t)
            bar.refresh()

    try:
        drive(sim, end, fsw.step if fsw is not None else None,
              fsw.dt_controller if fsw is not None else 0.0, on_record)
    except SimulationError as exc:
        error = str(exc)
    except KeyboardInterrupt:
        interrupted = True
        error = "interrupted (Ctrl-C)"
    finally:
        wall = time.perf_counter() - wall0
        if bar is not None:
            bar.close()
        if recorder is not None:
            recorder.close()
    summary = build_summary(sim, recorder, wall, error)
    summary.update(analysis.summary())
    if out_dir is not None:
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        (out_dir / "events.json").write_text(
            json.dumps([e.as_dict() for e in sim.event_log], indent=2) + "\n")
    return RunResult(summary=summary, sim=sim, error=error, interrupted=interrupted)


def drive(sim: Simulator, end: float, frame_step: Callable[[], None] | None, dt_frame: float,
          on_record: Callable[[], None]) -> None:
    """The run loop shared by batch and SIL: flight-software frames at t_k = k dt_frame (the
    frame hook runs at the frame's time, before integrating on), records at the current
    recording interval, until ``end`` or the end of the run. Batch passes the in-process flight
    software as ``frame_step``; the SIL physics node passes its lockstep exchange, so both make
    the same sequence of integrator calls."""
    big = float("inf")
    k_frame = 0
    t_fsw = big
    if frame_step is not None:
        frame_step()
        k_frame = 1
        t_fsw = dt_frame
    on_record()
    t_rec = sim.t + (sim.record_interval_s or sim.h)
    while sim.t < end - 1e-12 and not sim.ended:
        sim.advance_to(min(end, t_rec, t_fsw))
        if frame_step is not None and sim.t >= t_fsw - 1e-9:
            frame_step()
            k_frame += 1
            t_fsw = k_frame * dt_frame
        if sim.t >= t_rec - 1e-9 or sim.ended or sim.t >= end - 1e-12:
            on_record()
            t_rec = sim.t + (sim.record_interval_s or sim.h)


def build_summary(sim: Simulator, recorder: BagRecorder | None, wall_s: float,
                  error: str | None) -> dict[str, Any]:
    """The run summary (the MSL scenario adds its mission-specific keys on top)."""
    m = sim.model
    events = []
    for e in sim.event_log:
        events.append({"name": e.name, "time_s": e.time_s, "body": e.body,
                       "mach": e.state.get("mach"), "velocity_mps": e.state.get("airspeed_mps"),
                       "altitude_agl_m": e.state.get("altitude_agl_m")})
    lines: dict[str, Any] = {}
    for j, name in enumerate(m.line_names):
        lines[name] = {"peak_tension_N": float(sim.line_peaks[j, 0]),
                       "peak_time_s": float(sim.line_peaks[j, 1])}
    flight, _, _ = sim.outputs()
    bodies = {}
    for b in m.bodies:
        st = sim.status[b.name]
        entry: dict[str, Any] = {"status": st}
        if st == "free":
            fo = flight[b.index]
            entry.update({"mach": float(fo[FO_MACH]), "airspeed_mps": float(fo[FO_AIRSPEED]),
                          "altitude_agl_m": float(fo[FO_ALT_AGL])})
        bodies[b.name] = entry
    return {
        "scenario": m.scenario.name,
        "source": m.source,
        "completed": error is None,
        "error": error,
        "events": events,
        "lines": lines,
        "bodies_at_end": bodies,
        "run": {"wall_time_s": wall_s, "sim_time_s": sim.t,
                "real_time_factor": (sim.t / wall_s) if wall_s > 0 else float("inf"),
                "records": recorder.samples if recorder else 0},
    }

