"""Flight software in the loop, in-process (batch mode): navigation, sequencer, entry guidance and
the phase-plane RCS controller called at their own fixed rates on sim time.

This is orchestration: it is the only module that hands plant data to flight software, and it
does so as plain arrays (what the SIL nodes receive as messages). Navigation is perfect (truth
state of the vehicle body; air-relative velocity without wind knowledge; the sensed drag is the
accelerometer's non-gravitational acceleration along the air velocity). The onboard atmosphere
is the nominal table (no density dispersion: the flight software does not know it).
"""

from __future__ import annotations

import math
from dataclasses import asdict, replace
from dataclasses import replace as dc_replace
from typing import Any

import numpy as np

from edl_sim_node.app.hda_plant import BodySensor, HdaPlant
from edl_sim_node.dynamics.kernel import derivative
from edl_sim_node.dynamics.layout import (
    BP_MASS,
    EP_GM,
    EP_J2,
    EP_OMEGA,
    EP_REQ,
    FO_ALT_AGL,
    FO_MACH,
    STATE_SIZE,
)
from edl_sim_node.dynamics.model import Model
from edl_sim_node.dynamics.simulator import Simulator
from edl_sim_node.environment.gravity import gravity_accel_N
from gnc_nodes.entry_reference import EntryInterfaceState
from gnc_nodes.fsw import (
    ControllerTask,
    DescentFsw,
    FswConfig,
    GuidanceTask,
    NavFrame,
    SequencerTask,
)
from gnc_nodes.phase_plane import PhasePlaneAxisConfig, msl_entry_axis_configs
from msgs_config.scenario import FlightSoftwareSpec, RadarSpec
from msgs_config.site_frame import SiteFrame
from sensors_hda.hda import HdaConfig, HdaTask
from sensors_hda.radar import DopplerRadar, RadarConfig, measure_from_truth


def navigate(sim: Simulator, body: str, k: int,
             events: tuple[tuple[str, float], ...] = ()) -> NavFrame:
    """Perfect navigation of ``body`` (its composite c.g.) at frame k."""
    i = sim.body_index(body)
    o = STATE_SIZE * i
    y = sim.y
    r, v = y[o : o + 3].copy(), y[o + 3 : o + 6].copy()
    ep = sim.model.ep
    om = ep[EP_OMEGA]
    v_air = np.array([v[0] + om * r[1], v[1] - om * r[0], v[2]])
    flight, _, _ = sim.outputs()
    dy = np.empty_like(y)
    derivative(sim.t, y, dy, sim.P)
    g = gravity_accel_N(r, ep[EP_GM], ep[EP_J2], ep[EP_REQ]) if sim.model.ep[5] > 0.5 else 0.0
    a_ng = dy[o + 3 : o + 6] - g - sim.extF_N[i] / sim.bp[i, BP_MASS]
    V = float(np.linalg.norm(v_air))
    drag = float(-a_ng @ v_air / V) if V > 0 else 0.0
    return NavFrame(k, sim.t, r, v, y[o + 6 : o + 10].copy(), y[o + 10 : o + 13].copy(), v_air,
                    r / np.linalg.norm(r), float(flight[i, FO_MACH]), max(drag, 0.0), events)


def trim_aero(model: Model, body: str, alpha_trim_rad: float) -> tuple[np.ndarray, ...]:
    """(Mach, CD, L/D) of a body's aero table at the trim total angle of attack.

    D = CA cos a + CN sin a, L = CN cos a - CA sin a (wind-plane resolution of the axial force
    along -x_B and the normal force opposing the cross-flow), L/D = |L| / D.
    """
    b = model.bodies[model.body_index[body]]
    assert b.aero is not None
    tab = model.aero_tables[b.aero.table_index]
    a = abs(alpha_trim_rad)
    CA = np.array([np.interp(a, tab.alpha_rad, tab.CA[k]) for k in range(len(tab.mach))])
    CN = np.array([np.interp(a, tab.alpha_rad, tab.CN[k]) for k in range(len(tab.mach))])
    CD = CA * math.cos(a) + CN * math.sin(a)
    CL = CN * math.cos(a) - CA * math.sin(a)
    return tab.mach.copy(), CD, np.abs(CL) / CD


def build_fsw_config(sim: Simulator, spec: FlightSoftwareSpec) -> dict[str, Any]:
    """The flight-software configuration as plain JSON-able data (``FswConfig.from_dict``).

    The onboard vehicle model is the entry body's aero table at trim and its composite mass at
    t = 0; the onboard atmosphere is the nominal table (no dispersion); the reference trajectory
    starts from the navigated state at t = 0. The guidance target (given, or the end of the
    reference) is resolved here so that every consumer agrees on it.
    """
    model = sim.model
    body = spec.vehicle_body
    i = sim.body_index(body)
    alpha = math.radians(spec.trim_alpha_deg)
    mach, CD, LD = trim_aero(model, body, alpha)
    b = model.bodies[i]
    assert b.aero is not None
    atm = model.atmosphere
    assert atm is not None, "flight software needs the atmosphere table"
    nav = navigate(sim, body, 0)
    es = EntryInterfaceState.from_inertial(nav.t_s, nav.r_N, nav.v_N, float(model.ep[EP_OMEGA]))
    g = spec.guidance
    settings: dict[str, Any] = {
        "target_latitude_rad": (math.radians(g.target_latitude_deg)
                                if g.target_latitude_deg is not None else None),
        "target_longitude_rad": (math.radians(g.target_longitude_deg)
                                 if g.target_longitude_deg is not None else None),
        "target_latitude_is_geodetic": not g.target_latitude_geocentric,
        "final_velocity_mps": g.final_velocity_mps,
        "reference_bank_rad": math.radians(g.reference_bank_deg),
        "prebank_rad": math.radians(g.prebank_deg),
        "overcontrol_gain": g.overcontrol_gain if g.enabled else 0.0,
        "heading_alignment_velocity_mps": g.heading_alignment_velocity_mps if g.enabled else 0.0,
        "bank_rate_limit_rad_per_s": math.radians(g.bank_rate_limit_deg_per_s),
    }
    c = spec.controller
    roll, pitch, yaw = msl_entry_axis_configs()

    def jets(a: PhasePlaneAxisConfig) -> PhasePlaneAxisConfig:
        return replace(a, thrust_N=c.thrust_N, moment_arm_m=c.moment_arm_m,
                       n_jets_per_direction=c.jets_per_direction, isp_s=c.isp_s)

    roll = replace(jets(roll), deadband_rad=math.radians(c.deadband_deg),
                   rate_limit_radps=math.radians(c.rate_limit_deg_per_s))
    r = spec.rates
    s = spec.sequencer
    d: dict[str, Any] = {
        "vehicle_body": body,
        "trim_alpha_rad": alpha,
        "rates": {"controller_hz": r.controller_hz,
                  "guidance_every": max(1, round(r.controller_hz / r.guidance_hz)),
                  "sequencer_every": max(1, round(r.controller_hz / r.sequencer_hz))},
        "sequencer": {"guidance_start_drag_mps2": s.guidance_start_drag_mps2,
                      "mortar_fire_mach": s.mortar_fire_mach,
                      "subsonic_deploy_mach": s.subsonic_deploy_mach,
                      "backshell_separation_delay_s": s.backshell_separation_delay_s,
                      "heat_shield_jettison_delay_s": s.heat_shield_jettison_delay_s,
                      "chute_cutoff_altitude_m": s.chute_cutoff_altitude_m,
                      "powered_descent_delay_s": s.powered_descent_delay_s},
        "guidance": {
            "vehicle": {"mass_kg": float(sim.bp[i, BP_MASS]), "area_m2": b.aero.area_m2,
                        "mach": mach.tolist(), "drag_coefficient": CD.tolist(),
                        "lift_to_drag": LD.tolist()},
            "atmosphere": {"altitude_m": atm.altitude_m.tolist(),
                           "density_kg_per_m3": atm.density_kg_per_m3.tolist(),
                           "speed_of_sound_mps": atm.speed_of_sound_mps.tolist()},
            "entry_state": asdict(es),
            "settings": settings,
        },
        "controller": {"mode": c.mode, "axes": [asdict(a) for a in (roll, jets(pitch),
                                                                    jets(yaw))]},
    }
    radar = model.scenario.sensors.radar
    if radar is not None:
        from sensors_hda.radar import beam_directions_B

        d["radar"] = {"beams_B": beam_directions_B(tuple(radar.off_axis_deg),
                                                   tuple(radar.clock_deg)).tolist(),
                      "every": max(1, round(r.controller_hz / radar.rate_hz))}
    d["lander_body"] = spec.lander_body
    d["handover_event"] = spec.handover_event
    d["start_phase"] = spec.start_phase
    d.update(descent_fsw_config(sim, spec))
    gt = GuidanceTask(FswConfig.from_dict(d))
    if gt.guidance is not None:
        d["target"] = {"latitude_rad": gt.guidance.target_latitude_geocentric_rad,
                       "longitude_rad": gt.guidance.target_longitude_rad,
                       "range_radius_m": gt.reference.range_radius_m}
    return d


def descent_fsw_config(sim: Simulator, spec: FlightSoftwareSpec) -> dict[str, Any]:
    """The ``site``, ``descent``, ``lidar`` and ``hda`` keys of the flight-software dict.

    The descent software knows the lander's own mass and inertia (after heat-shield jettison),
    the engines (count, thrust, minimum throttle, Isp, axis, torque authority) and the effective
    gravity at the site ``g = -(g_N + omega x (omega x r)) . up`` (J2 model, constant over the
    descent); the hazard detection knows the lidar mount relative to the lander's c.g.
    """
    from edl_sim_node.app.hda_plant import lander_mass_props, site_frame_from_scenario

    sc = sim.model.scenario
    out: dict[str, Any] = {}
    lidar = sc.sensors.lidar
    if lidar is not None:
        out["lidar"] = {"every": max(1, round(spec.rates.controller_hz / lidar.rate_hz))}
    pd = spec.powered_descent
    if pd is None or sc.descent_engines is None or spec.lander_body is None:
        return out
    ep = sim.model.ep
    om = float(ep[EP_OMEGA])
    site = site_frame_from_scenario(sc, om)
    r_site_N = site.position_N(0.0, np.zeros(3))
    g_N = gravity_accel_N(r_site_N, ep[EP_GM], ep[EP_J2], ep[EP_REQ])
    w = np.array([0.0, 0.0, om])
    g_eff = g_N - np.cross(w, np.cross(w, r_site_N))
    up_N = site.R_EN(0.0).T @ np.array([0.0, 0.0, 1.0])
    eng = sc.descent_engines
    mass, inertia = lander_mass_props(sim, spec.lander_body)
    out["site"] = site.as_dict()
    out["descent"] = {
        "guidance": {"engine_count": eng.engine_count,
                     "engine_thrust_max_N": eng.thrust_per_engine_N,
                     "min_throttle": eng.min_throttle, "isp_s": eng.isp_s,
                     "gravity_mps2": float(-(g_eff @ up_N)),
                     "terminal_height_m": pd.terminal_height_m,
                     "terminal_speed_mps": pd.terminal_speed_mps,
                     "terminal_kp_per_s": pd.terminal_kp_per_s,
                     "terminal_kv_per_s": pd.terminal_kv_per_s,
                     "peak_throttle": pd.peak_throttle, "t_go_max_s": pd.t_go_max_s,
                     "touchdown_height_m": -1.0e9},  # engines off at the touchdown event
        "mass_kg": mass, "inertia_diag_kg_m2": inertia,
        "thrust_axis_B": list(eng.thrust_axis_B), "max_torque_Nm": list(eng.max_torque_Nm),
        "divert_tilt_rad": math.radians(pd.divert_tilt_deg),
        "divert_duration_s": pd.divert_duration_s, "divert_throttle": pd.divert_throttle,
        "natural_frequency_radps": pd.attitude.natural_frequency_radps,
        "damping_ratio": pd.attitude.damping_ratio,
        "retarget_threshold_m": spec.hda.retarget_threshold_m if spec.hda else 1.0,
    }
    h = spec.hda
    if h is not None and lidar is not None:
        b = sim.model.bodies[sim.body_index(lidar.body)]
        out["hda"] = {
            "enabled": h.enabled, "map_size_m": h.map_size_m, "cell_m": h.cell_m,
            "hazard": {"slope_max_deg": h.slope_max_deg, "roughness_max_m": h.roughness_max_m,
                       "footprint_diameter_m": h.footprint_m, "pad_count": h.pad_count,
                       "pad_diameter_m": h.pad_diameter_m, "min_coverage": h.min_coverage},
            "weights": {"distance_scale_m": h.distance_scale_m},
            "selection_altitudes_m": list(h.selection_altitudes_m),
            "site_clearance_m": h.site_clearance_m,
            "boresight_B": list(lidar.boresight_B), "column_axis_B": list(lidar.column_axis_B),
            # relative to the navigated point, the lander's own c.g.
            "position_B_m": [float(x) for x in np.asarray(lidar.position_B_m)
                             - b.props.cg_B_m],
        }
    return out


class RadarUnit(BodySensor):
    """The plant side of the radar: true state of its body at a radar frame, power (no returns
    before the enabling event, the heat shield blocks the beams), the sensor model of
    sensors_hda.radar, and its messages. The antenna sits at the body's c.g. (our choice)."""

    def __init__(self, sim: Simulator, spec: RadarSpec) -> None:
        super().__init__(sim, spec)
        self.radar = DopplerRadar(RadarConfig(
            off_axis_deg=tuple(spec.off_axis_deg), clock_deg=tuple(spec.clock_deg),
            max_range_m=spec.max_range_m, range_sigma_frac=spec.range_sigma_frac,
            velocity_sigma_mps=spec.velocity_sigma_mps, seed=spec.seed))

    def truth(self) -> list[float]:
        """[r_N (3), v_rel_N (3), q_BN (4), altitude AGL, powered] of the radar's body."""
        sim = self.sim
        i = sim.body_index(self.spec.body)
        o = STATE_SIZE * i
        r, v, q = sim.y[o : o + 3], sim.y[o + 3 : o + 6], sim.y[o + 6 : o + 10]
        om = float(sim.model.ep[EP_OMEGA])
        vrel = [v[0] + om * r[1], v[1] - om * r[0], v[2]]
        flight, _, _ = sim.outputs()
        return [*map(float, r), *map(float, vrel), *map(float, q),
                float(flight[i, FO_ALT_AGL]), 1.0 if self.powered() else 0.0]


class FlightSoftware:
    """Batch mode: the three flight-software tasks called in frame order (gnc_nodes.fsw)."""

    def __init__(self, sim: Simulator, spec: FlightSoftwareSpec,
                 config: dict[str, Any] | None = None) -> None:
        self.sim = sim
        self.spec = spec
        self.config_dict = config if config is not None else build_fsw_config(sim, spec)
        self.cfg = FswConfig.from_dict(self.config_dict)
        self.body = self.cfg.vehicle_body
        self.sequencer = SequencerTask(self.cfg)
        self.guidance_task = GuidanceTask(self.cfg)
        self.controller_task = ControllerTask(self.cfg)
        self.guidance = self.guidance_task.guidance
        self.reference = self.guidance_task.reference
        self.dt_controller = self.cfg.dt_s
        self.frame = 0
        self._pending: list[tuple[str, float]] = []
        sim.listeners.append(lambda rec: self._pending.append((rec.name, rec.time_s)))
        self.miss_at_mortar_fire_m: float | None = None
        radar = sim.model.scenario.sensors.radar
        self.radar = RadarUnit(sim, radar) if radar is not None else None
        #: called with (t_ns, measurement, powered) at every radar frame (the recorder)
        self.radar_listeners: list[Any] = []
        self.hda_plant = HdaPlant.build(sim)
        self.descent = DescentFsw(self.cfg) if "descent" in self.config_dict else None
        self.hda = (HdaTask(HdaConfig.from_dict(self.config_dict["hda"]),
                            SiteFrame.from_dict(self.config_dict["site"]))
                    if "hda" in self.config_dict else None)
        self.site_E_m: tuple[float, ...] = ()
        self._relayed: tuple[float, ...] = ()
        self.hda_enabled = bool(self.config_dict["hda"]["enabled"]) if self.hda else None
        #: called with (t_s, site_E_m, lander body) when a new site reaches the descent
        self.site_listeners: list[Any] = []
        #: called with (t_ns, points_S) at every lidar frame, (t_ns, HdaTask) after each
        #: selection and at every lidar frame, (t_ns, EngineCommand) every descent frame
        self.lidar_listeners: list[Any] = []
        self.hda_listeners: list[Any] = []
        self.descent_listeners: list[Any] = []
        #: called with (t_ns, nav, guidance values or None, rcs values) every frame (recorder)
        self.frame_listeners: list[Any] = []

    @property
    def control(self) -> Any:
        return self.controller_task.control

    @property
    def command(self) -> Any:
        return self.guidance_task.command

    def step(self) -> None:
        """One controller frame at the simulator's current time (call every dt_controller)."""
        sim = self.sim
        k = self.frame
        self.frame += 1
        events = tuple(self._pending)
        self._pending.clear()
        plant = self.hda_plant
        start = frame_start(sim, self.config_dict, plant, k, events)
        if start is None:
            return
        nb, nav = start
        if self.site_E_m:
            nav = dc_replace(nav, site_E_m=self.site_E_m)
            if self.site_E_m != self._relayed:
                self._relayed = self.site_E_m
                for fn in self.site_listeners:
                    fn(nav.t_s, self.site_E_m, nb)
        cloud = None
        if plant is not None and plant.lidar_due(k, self.cfg.lidar_every):
            cloud = plant.lidar_frame()
            nav = dc_replace(nav, lidar_frame=True)
            for fn in self.lidar_listeners:
                fn(round(sim.t * 1e9), cloud)
        if (self.radar is not None and self.cfg.radar_every and k % self.cfg.radar_every == 0
                and self.radar.available()):
            truth = self.radar.truth()
            m = measure_from_truth(self.radar.radar, truth)
            for fn in self.radar_listeners:
                fn(round(sim.t * 1e9), m, truth[11] > 0.5)
            nav = dc_replace(nav, radar_frame=True, radar_range_m=tuple(map(float, m.range_m)))
        for name in self.sequencer.step(nav):
            apply_command(sim, name)
            if name == "mortar_fire_supersonic":
                from edl_sim_node.app.analysis import distance_to_target_m

                self.miss_at_mortar_fire_m = distance_to_target_m(
                    self.config_dict["target"], nav.t_s, nav.r_N, float(sim.model.ep[EP_OMEGA]))
        self.guidance_task.step(nav)
        bank = self.guidance_task.command.bank_rad if self.guidance_task.command else 0.0
        torque = self.controller_task.step(nav, bank)
        if sim.status.get(self.body) == "free":
            sim.extM_B[sim.body_index(self.body)] = torque
        if self.descent is not None:
            if cloud is not None and self.hda is not None:
                site = self.hda.process(nav.t_s, nav.r_N, nav.v_N, nav.q_BN, cloud)
                if site is not None:
                    self.site_E_m = site
                for fn in self.hda_listeners:
                    fn(round(sim.t * 1e9), self.hda, self.site_E_m)
            cmd = self.descent.step(nav)
            if plant is not None and plant.engine is not None:
                plant.engine.apply(cmd.thrust_N, cmd.torque_B_Nm)
            for fn in self.descent_listeners:
                fn(round(sim.t * 1e9), cmd)
        if self.frame_listeners:
            t_ns = round(nav.t_s * 1e9)
            g = self.guidance_task.values() if self.guidance_task.due(k) else None
            r = self.controller_task.values()
            for fn in self.frame_listeners:
                fn(t_ns, nav, g, r)

    def guidance_values(self) -> list[float]:
        return self.guidance_task.values()

    def rcs_values(self) -> list[float]:
        return self.controller_task.values()


def frame_start(sim: Simulator, cfg: dict[str, Any], plant: HdaPlant | None, k: int,
                events: tuple[tuple[str, float], ...]) -> tuple[str, NavFrame] | None:
    """The start of flight-software frame k, batch and SIL alike: the navigated body, the
    terrain contact update (which may fire the touchdown), the navigation frame; None when the
    navigated body no longer flies (no flight software runs then)."""
    nb = nav_body(sim, cfg)
    if sim.status.get(nb) != "free":
        return None
    if plant is not None:
        plant.frame_start()
        if sim.status.get(nb) != "free":  # touched down at this frame's contact update
            return None
    return nb, navigate(sim, nb, k, events)


def nav_body(sim: Simulator, cfg: dict[str, Any]) -> str:
    """The body the onboard navigation follows: the entry vehicle, then the lander from the
    handover event on (the IMU rides on the lander, stowed inside the entry vehicle until
    backshell separation)."""
    lander, ev = cfg.get("lander_body"), cfg.get("handover_event")
    if lander and ev in sim.fired and sim.status.get(lander) == "free":
        return str(lander)
    return str(cfg["vehicle_body"])


def apply_command(sim: Simulator, name: str) -> None:
    """Execute a flight-software event command if the scenario defines that event."""
    if name in sim.model.event_names:
        sim.command(name)
