"""Flight software as three tasks with data-only interfaces, run identically in batch and SIL.

Each controller frame k (time ``t_k = k / controller_hz``) the plant hands the flight software
one :class:`NavFrame` (navigated state of the vehicle and the physics events reported since the
previous frame). In that frame, in this order:

1. :class:`SequencerTask` returns the event commands to execute now (``gnc_nodes.sequencer``);
2. :class:`GuidanceTask`, on its frames (every ``guidance_every`` frames), updates the entry
   guidance bank command;
3. :class:`ControllerTask` turns the latest bank command into RCS body torques, held until the
   next frame.

Guidance and controller stop (the controller commands zero torque, the guidance holds its last
command) from the frame that reports ``mortar_fire_supersonic``. The configuration is one plain
dict (:func:`FswConfig.from_dict`), written by the orchestration layer, so a ROS node builds the
very same objects from a JSON file. No plant imports here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gnc_nodes.attitude_command import entry_control_errors, wrap_angle_rad
from gnc_nodes.entry_guidance import EntryGuidance, EntryGuidanceConfig, GuidanceCommand
from gnc_nodes.entry_reference import AtmosphereProfile, EntryInterfaceState, EntryVehicle
from gnc_nodes.phase_plane import ControlOutput, PhasePlaneAxisConfig, PhasePlaneController
from gnc_nodes.sequencer import Sequencer, SequencerConfig, radar_altitude_m
from msgs_config.topics import NAV_FIELDS as _NAV_FIELDS

#: navigation fields, in message order (the topic map's list, re-exported here)
NAV_FIELDS = _NAV_FIELDS
EVENT_PREFIX = "event:"
STOP_EVENT = "mortar_fire_supersonic"
PHASE_CODES = {"pre_bank": 0.0, "range_control": 1.0, "heading_alignment": 2.0}


@dataclass(frozen=True)
class NavFrame:
    """What the flight software knows at frame k (SI, inertial frame N)."""

    k: int
    t_s: float
    r_N: np.ndarray
    v_N: np.ndarray
    q_BN: np.ndarray
    omega_BN_B: np.ndarray
    v_air_N: np.ndarray
    up_N: np.ndarray
    mach: float
    drag_mps2: float
    events: tuple[tuple[str, float], ...] = ()
    #: a radar measurement belongs to this frame (its ranges arrive separately)
    radar_frame: bool = False
    #: radar slant ranges of this frame (batch: filled by the loop; SIL: by the sequencer node)
    radar_range_m: tuple[float, ...] = ()
    #: a flash-lidar frame belongs to this frame (its cloud arrives separately)
    lidar_frame: bool = False
    #: the landing site selected by hazard detection up to the previous frame (site frame E),
    #: relayed by the frame loop; () before the first selection
    site_E_m: tuple[float, ...] = ()

    def names_values(self) -> tuple[list[str], list[float]]:
        """Named float array of this frame (``NAV_FIELDS`` then ``event:<name>`` = time)."""
        vals = [self.t_s, *self.r_N, *self.v_N, *self.q_BN, *self.omega_BN_B, *self.v_air_N,
                *self.up_N, self.mach, self.drag_mps2, float(self.k), float(self.radar_frame),
                float(self.lidar_frame), float(bool(self.site_E_m)),
                *(self.site_E_m if self.site_E_m else (0.0, 0.0, 0.0))]
        names = list(NAV_FIELDS) + [EVENT_PREFIX + n for n, _ in self.events]
        return names, [float(v) for v in vals] + [float(t) for _, t in self.events]

    @classmethod
    def from_names_values(cls, names: Sequence[str], values: Sequence[float]) -> NavFrame:
        n = len(NAV_FIELDS)
        if list(names[:n]) != list(NAV_FIELDS):
            raise ValueError(f"navigation message fields {list(names[:n])} != {NAV_FIELDS}")
        v = np.asarray(values[:n], dtype=float)
        events = tuple((str(nm)[len(EVENT_PREFIX):], float(t))
                       for nm, t in zip(names[n:], values[n:], strict=True))
        return cls(int(v[22]), float(v[0]), v[1:4].copy(), v[4:7].copy(), v[7:11].copy(),
                   v[11:14].copy(), v[14:17].copy(), v[17:20].copy(), float(v[20]), float(v[21]),
                   events, bool(v[23] > 0.5), lidar_frame=bool(v[24] > 0.5),
                   site_E_m=tuple(float(x) for x in v[26:29]) if v[25] > 0.5 else ())


@dataclass(frozen=True)
class FswConfig:
    """Everything the flight software is configured with (see ``from_dict``)."""

    vehicle_body: str
    trim_alpha_rad: float
    controller_hz: float
    guidance_every: int
    sequencer_every: int
    sequencer: SequencerConfig
    guidance: EntryGuidanceConfig
    control_mode: str
    axes: tuple[PhasePlaneAxisConfig, PhasePlaneAxisConfig, PhasePlaneAxisConfig]
    raw: dict[str, Any] = field(repr=False, default_factory=dict)
    #: radar beam off-axis angles (for the radar altitude) and frames per radar measurement
    radar_beams_B: tuple[tuple[float, float, float], ...] = ()
    radar_every: int = 0
    #: frames per lidar frame (0: no lidar)
    lidar_every: int = 0
    #: "entry" or "descent" (the run starts after heat-shield jettison: entry tasks off)
    start_phase: str = "entry"

    @property
    def dt_s(self) -> float:
        return 1.0 / self.controller_hz

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FswConfig:
        g = d["guidance"]
        veh = g["vehicle"]
        atm = g["atmosphere"]
        gc = EntryGuidanceConfig(
            vehicle=EntryVehicle(mass_kg=veh["mass_kg"], reference_area_m2=veh["area_m2"],
                                 mach=np.array(veh["mach"]),
                                 drag_coefficient=np.array(veh["drag_coefficient"]),
                                 lift_to_drag=np.array(veh["lift_to_drag"])),
            atmosphere=AtmosphereProfile(np.array(atm["altitude_m"]),
                                         np.array(atm["density_kg_per_m3"]),
                                         np.array(atm["speed_of_sound_mps"])),
            entry_state=EntryInterfaceState(**g["entry_state"]),
            **g["settings"],
        )
        axes = tuple(PhasePlaneAxisConfig(**a) for a in d["controller"]["axes"])
        assert len(axes) == 3
        return cls(
            vehicle_body=d["vehicle_body"], trim_alpha_rad=d["trim_alpha_rad"],
            controller_hz=d["rates"]["controller_hz"],
            guidance_every=int(d["rates"]["guidance_every"]),
            sequencer_every=int(d["rates"]["sequencer_every"]),
            sequencer=SequencerConfig(**d["sequencer"]), guidance=gc,
            control_mode=d["controller"]["mode"], axes=axes, raw=d,
            radar_beams_B=tuple(tuple(b) for b in d.get("radar", {}).get("beams_B", ())),
            radar_every=int(d.get("radar", {}).get("every", 0)),
            lidar_every=int(d.get("lidar", {}).get("every", 0)),
            start_phase=str(d.get("start_phase", "entry")),
        )


class SequencerTask:
    def __init__(self, cfg: FswConfig) -> None:
        self.cfg = cfg
        self.sequencer = (Sequencer.after_heat_shield_jettison(cfg.sequencer)
                          if cfg.start_phase == "descent" else Sequencer(cfg.sequencer))
        self.radar_altitude_m = math.nan  # latest radar altitude (held between measurements)

    def step(self, nav: NavFrame) -> list[str]:
        self.sequencer.hear(nav.events)
        if nav.radar_range_m:
            self.radar_altitude_m = radar_altitude_m(nav.radar_range_m, self.cfg.radar_beams_B,
                                                     nav.q_BN, nav.up_N)
        if nav.k % self.cfg.sequencer_every:
            return []
        return self.sequencer.update(nav.t_s, nav.mach, nav.drag_mps2, self.radar_altitude_m)


class GuidanceTask:
    def __init__(self, cfg: FswConfig) -> None:
        from gnc_nodes.entry_guidance import build_reference

        self.cfg = cfg
        self.command: GuidanceCommand | None = None
        self.active = cfg.start_phase != "descent"
        if not self.active:  # no entry left to fly: no reference trajectory either
            self.reference: Any = None
            self.guidance: Any = None
            return
        self.reference = build_reference(cfg.guidance)
        self.guidance = EntryGuidance(cfg.guidance, self.reference)

    def due(self, k: int) -> bool:
        return k % self.cfg.guidance_every == 0

    def step(self, nav: NavFrame) -> GuidanceCommand | None:
        if any(n == STOP_EVENT for n, _ in nav.events):
            self.active = False
        if self.active and self.due(nav.k):
            self.command = self.guidance.update(nav.t_s, nav.r_N, nav.v_N, nav.drag_mps2)
        return self.command

    def values(self) -> list[float]:
        c = self.command
        if c is None:
            return [0.0] * 9
        return [c.bank_rad, c.bank_magnitude_rad, c.range_to_go_m, c.predicted_range_m,
                c.crossrange_m, c.LD_vertical_cmd, c.velocity_mps, float(c.reversals),
                PHASE_CODES.get(c.phase, -1.0)]

    @staticmethod
    def bank_from_values(values: Sequence[float]) -> float:
        return float(values[0])


class ControllerTask:
    def __init__(self, cfg: FswConfig) -> None:
        self.cfg = cfg
        self.controller = PhasePlaneController(cfg.axes)
        self.control: ControlOutput | None = None
        self.active = cfg.start_phase != "descent"
        self.bank_rad = 0.0
        self.bank_error_rad = 0.0
        self.torque_B_Nm = np.zeros(3)

    def step(self, nav: NavFrame, bank_cmd_rad: float) -> np.ndarray:
        """Body torque to hold over [t_k, t_k+1)."""
        if any(n == STOP_EVENT for n, _ in nav.events):
            self.active = False
        if not self.active:
            self.torque_B_Nm = np.zeros(3)
            return self.torque_B_Nm
        att, rate = entry_control_errors(nav.q_BN, nav.omega_BN_B, nav.v_air_N, nav.up_N,
                                         bank_cmd_rad, self.cfg.trim_alpha_rad,
                                         self.cfg.control_mode)  # type: ignore[arg-type]
        self.bank_error_rad = float(att[0])
        self.bank_rad = wrap_angle_rad(bank_cmd_rad + self.bank_error_rad)
        self.control = self.controller.update(nav.t_s, att, rate)
        self.torque_B_Nm = np.asarray(self.control.torque_B_Nm, dtype=float)
        return self.torque_B_Nm

    def values(self) -> list[float]:
        """msgs_config RCS_FIELDS order."""
        c = self.control
        if c is None:
            return [0.0] * 7 + [self.bank_rad, self.bank_error_rad, 0.0, 0.0, 0.0, 0.0]
        return [*map(float, self.torque_B_Nm), *map(float, c.jet_cmd), float(c.propellant_kg),
                self.bank_rad, self.bank_error_rad, *map(float, c.on_time_s),
                float(sum(c.n_firings))]


class DescentFsw:
    """Powered descent in the frame loop: the navigated lander state in the site frame E and
    the latest selected site into :class:`gnc_nodes.descent.DescentTask` (configuration keys
    ``site`` and ``descent`` of the flight-software dict). A site selected by hazard detection
    in frame k is used from frame k + 1 (the SIL hazard node's answer to frame k)."""

    def __init__(self, cfg: FswConfig) -> None:
        from gnc_nodes.descent import DescentConfig, DescentTask
        from msgs_config.site_frame import SiteFrame

        self.cfg = cfg
        self.site = SiteFrame.from_dict(cfg.raw["site"])
        self.task = DescentTask(DescentConfig.from_dict(cfg.raw["descent"]))

    def pose_E(self, nav: NavFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Navigated (r_E, v_E, R_EB) of the navigated point (the lander's c.g.)."""
        from msgs_config.attitude import dcm_from_quat

        r = self.site.position_E(nav.t_s, nav.r_N)
        v = self.site.velocity_E(nav.t_s, nav.r_N, nav.v_N)
        return r, v, self.site.R_EB(nav.t_s, dcm_from_quat(nav.q_BN))

    def step(self, nav: NavFrame) -> Any:
        """Engine command of this frame (``gnc_nodes.descent.EngineCommand``)."""
        if nav.site_E_m:
            self.task.set_site(np.asarray(nav.site_E_m, dtype=float))
        r, v, R = self.pose_E(nav)
        return self.task.step(nav.t_s, self.cfg.dt_s, nav.events, r, v, R, nav.omega_BN_B)

