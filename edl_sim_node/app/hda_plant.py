"""The plant side of hazard detection and powered descent: the landing-site frame, the terrain
(a DEM in E), the flash lidar's truth pose and frames, the descent engines acting on the lander,
and terrain contact (the ``touchdown`` event and its landed-safely verdict).

Orchestration (plant): it hands the sensors true poses and applies the flight software's engine
commands to the simulator; nothing here decides anything the flight software decides.

Terrain model: heights ``h(x, y)`` of ``sensors_hda.terrain.Dem`` in the site frame E over the
reference ground (``environment.ground_altitude_m`` above the ellipsoid), the reference ground
itself outside the DEM; E is flat (the ground's curvature below it, d^2 / 2R, is 1.5 mm at
100 m from the site and is ignored). Equations: docs/hda_descent.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from edl_sim_node.dynamics.layout import EP_OMEGA, STATE_SIZE
from edl_sim_node.dynamics.quaternion import dcm_from_quat
from edl_sim_node.dynamics.simulator import EventRecord, Simulator
from edl_sim_node.environment import mars
from edl_sim_node.environment.geodesy import enu_to_pcpf_dcm, pcpf_from_geodetic
from gnc_nodes.powered_descent import G0_MPS2
from msgs_config.scenario import (
    DescentEnginesSpec,
    LandingGearSpec,
    LidarSpec,
    Scenario,
)
from msgs_config.site_frame import SiteFrame
from sensors_hda.lidar import FlashLidar, LidarFrame
from sensors_hda.terrain import Dem
from sensors_hda.terrain_spec import dem_from_spec, lidar_config_from_spec


def site_frame_from_scenario(sc: Scenario, omega_radps: float) -> SiteFrame:
    """E at the terrain site: geodetic latitude / longitude on the reference ground."""
    assert sc.terrain is not None
    s = sc.terrain.site
    lat, lon = math.radians(s.latitude_deg), math.radians(s.longitude_deg)
    r = pcpf_from_geodetic(lat, lon, sc.environment.ground_altitude_m, mars.R_EQUATOR_M,
                           mars.R_POLE_M)
    R_PE = enu_to_pcpf_dcm(lat, lon)
    return SiteFrame(np.asarray(r, dtype=float), np.asarray(R_PE, dtype=float).T, omega_radps)


def terrain_height_m(dem: Dem, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """DEM height, the reference ground (0) outside the DEM."""
    h = dem.height(x, y)
    return np.where(np.isfinite(h), h, 0.0)


def body_pose_E(sim: Simulator, site: SiteFrame, body: str
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(r of the body origin in E, ground-relative velocity of its c.g. in E, R_EB, omega_B)."""
    r_N, _, q, w = sim.reference_state(body)
    i = sim.body_index(body)
    o = STATE_SIZE * i
    R_NB = dcm_from_quat(q)
    t = sim.t
    return (site.position_E(t, r_N), site.velocity_E(t, sim.y[o : o + 3], sim.y[o + 3 : o + 6]),
            site.R_EB(t, R_NB), np.asarray(w, dtype=float))


class BodySensor:
    """A sensor on a body (``spec.body``) switched on by an event (``spec.enable_after_event``,
    None: from the start): it measures while its body flies and once it is powered."""

    def __init__(self, sim: Simulator, spec: Any) -> None:
        self.sim, self.spec = sim, spec

    def available(self) -> bool:
        return self.sim.status.get(self.spec.body) == "free"

    def powered(self) -> bool:
        ev = self.spec.enable_after_event
        return ev is None or ev in self.sim.fired


class LidarUnit(BodySensor):
    """Flash lidar (sensors_hda.lidar) on a body: truth pose, power, frames."""

    def __init__(self, sim: Simulator, spec: LidarSpec, site: SiteFrame, dem: Dem) -> None:
        super().__init__(sim, spec)
        self.site, self.dem = site, dem
        self.lidar = FlashLidar(lidar_config_from_spec(spec))

    def truth(self) -> list[float]:
        """``msgs_config.topics.LIDAR_TRUTH_FIELDS``: body origin in E, R_EB row-major, power."""
        r, _, R, _ = body_pose_E(self.sim, self.site, self.spec.body)
        return [*map(float, r), *map(float, R.ravel()), 1.0 if self.powered() else 0.0]


def lidar_frame_from_truth(lidar: FlashLidar, dem: Dem, truth: list[float]) -> LidarFrame | None:
    """One frame from the truth pose (None when the lidar is unpowered)."""
    if truth[12] < 0.5:
        return None
    return lidar.frame(np.asarray(truth[0:3]), np.asarray(truth[3:12]).reshape(3, 3), dem)


class EngineUnit:
    """Descent engines on a body: thrust along ``thrust_axis_B`` with the commanded magnitude
    (clamped to [min_throttle, 1] T_max, or off), the commanded torque clamped to the authority,
    both held over the frame (the force in N is fixed over the frame while the body turns by
    at most omega dt ~ 3 mrad); the propellant burnt over the frame, ``|T| dt / (Isp g0)``, is
    removed from the body at the next command (``Simulator.consume_mass``), or at the body's
    touchdown (the ``terrain_contact`` event: the last interval is booked and the engines cut
    before the lander is retired); no thrust once the propellant is gone. The attitude torque
    is differential throttling, so there is none without thrust."""

    def __init__(self, sim: Simulator, spec: DescentEnginesSpec) -> None:
        self.sim, self.spec = sim, spec
        self._contact_events = {e.name for e in sim.model.scenario.events
                                if e.when.terrain_contact is not None
                                and e.when.terrain_contact.body == spec.body}
        sim.listeners.append(self._on_event)
        self.i = sim.body_index(spec.body)
        self.thrust_max_N = spec.engine_count * spec.thrust_per_engine_N
        self.axis_B = np.asarray(spec.thrust_axis_B, dtype=float)
        self.axis_B /= np.linalg.norm(self.axis_B)
        self.propellant_left_kg = float(spec.propellant_kg)
        self.propellant_used_kg = 0.0
        self.thrust_N = 0.0
        self._t_last: float | None = None
        self.burn_time_s = 0.0
        self.peak_thrust_N = 0.0

    def _book(self) -> None:
        """Burn the propellant of the interval since the last command."""
        t = self.sim.t
        if self._t_last is not None and self.thrust_N > 0.0:
            dm = min(self.thrust_N * (t - self._t_last) / (self.spec.isp_s * G0_MPS2),
                     self.propellant_left_kg)
            if self.sim.status[self.spec.body] == "free" and dm > 0.0:
                self.sim.consume_mass(self.spec.body, dm)
            self.propellant_left_kg -= dm
            self.propellant_used_kg += dm
            self.burn_time_s += t - self._t_last
        self._t_last = t

    def _on_event(self, rec: EventRecord) -> None:
        if rec.name in self._contact_events and self.sim.status[self.spec.body] == "free":
            self._book()  # listeners run before the event's actions (the retire)
            self.thrust_N = 0.0
            self.sim.extF_N[self.i] = 0.0
            self.sim.extM_B[self.i] = 0.0

    def apply(self, thrust_N: float, torque_B_Nm: np.ndarray) -> None:
        """Hold this command from now to the next one."""
        sim = self.sim
        self._book()
        if sim.status[self.spec.body] != "free":
            self.thrust_N = 0.0
            sim.extF_N[self.i] = 0.0
            sim.extM_B[self.i] = 0.0
            return
        T = float(thrust_N)
        if T > 0.0:
            T = min(max(T, self.spec.min_throttle * self.thrust_max_N), self.thrust_max_N)
        if self.propellant_left_kg <= 0.0:
            T = 0.0
        self.thrust_N = max(T, 0.0)
        self.peak_thrust_N = max(self.peak_thrust_N, self.thrust_N)
        o = STATE_SIZE * self.i
        R_NB = dcm_from_quat(sim.y[o + 6 : o + 10])
        sim.extF_N[self.i] = R_NB @ (self.axis_B * self.thrust_N)
        M = np.clip(np.asarray(torque_B_Nm, dtype=float), -np.asarray(self.spec.max_torque_Nm),
                    np.asarray(self.spec.max_torque_Nm))
        sim.extM_B[self.i] = M if self.thrust_N > 0.0 else 0.0

    def off(self) -> None:
        self.apply(0.0, np.zeros(3))

    def summary(self) -> dict[str, Any]:
        return {"propellant_used_kg": self.propellant_used_kg,
                "propellant_left_kg": self.propellant_left_kg,
                "burn_time_s": self.burn_time_s, "peak_thrust_N": self.peak_thrust_N,
                "thrust_max_N": self.thrust_max_N}


@dataclass
class Touchdown:
    time_s: float
    position_E_m: np.ndarray
    velocity_mps: float
    horizontal_velocity_mps: float
    tilt_deg: float
    slope_deg: float
    max_rock_height_m: float
    on_dem: bool
    safe: bool
    reasons: list[str]


class TerrainContact:
    """Landing gear on the terrain: keeps the ``terrain_contact`` events' contact heights
    current and judges the touchdown.

    Pads k = 0..n-1 at ``p_k = (pad_x, rho cos(2 pi k / n), rho sin(2 pi k / n))`` in the body
    frame. With pad positions in E ``z_k = z_cg + dz_k`` and terrain heights ``h_k`` under them,
    pad k touches when ``z_cg = h_k - dz_k``; the contact height handed to the simulator is
    ``max_k (h_k - dz_k)`` (the c.g. height AGL at first contact), updated every frame
    (``Simulator.set_contact_height``; a step to a higher value fires the event at once).
    """

    def __init__(self, sim: Simulator, spec: LandingGearSpec, site: SiteFrame, dem: Dem,
                 up_B: tuple[float, ...] | np.ndarray = (-1.0, 0.0, 0.0)) -> None:
        self.sim, self.spec, self.site, self.dem = sim, spec, site, dem
        self.up_B = np.asarray(up_B, dtype=float) / float(np.linalg.norm(up_B))
        n, rho = spec.pad_count, spec.pad_ring_radius_m
        ang = 2.0 * math.pi * np.arange(n) / n
        self.pads_B = np.column_stack([np.full(n, spec.pad_x_m), rho * np.cos(ang),
                                       rho * np.sin(ang)])
        self.events = [e.name for e in sim.model.scenario.events
                       if e.when.terrain_contact is not None
                       and e.when.terrain_contact.body == spec.body]
        self.touchdown: Touchdown | None = None
        sim.listeners.append(self._on_event)

    def _heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return terrain_height_m(self.dem, x, y)

    def _largest_rock_m(self, r: np.ndarray, a: float, gx: float, gy: float) -> float:
        """Largest height of the DEM *nodes* within the pad ring's disk above the pad plane
        (nodes, not interpolated samples: a bilinear sample is never above its cell's highest
        node); the plane itself (0) when no node is inside (off the DEM)."""
        d, rho = self.dem, self.spec.pad_ring_radius_m
        ny, nx = d.heights.shape
        i0 = max(0, math.floor((r[0] - rho - d.x0) / d.posting_m))
        i1 = min(nx - 1, math.ceil((r[0] + rho - d.x0) / d.posting_m))
        j0 = max(0, math.floor((r[1] - rho - d.y0) / d.posting_m))
        j1 = min(ny - 1, math.ceil((r[1] + rho - d.y0) / d.posting_m))
        if i1 < i0 or j1 < j0:
            return 0.0
        xs = d.x0 + d.posting_m * np.arange(i0, i1 + 1)
        ys = d.y0 + d.posting_m * np.arange(j0, j1 + 1)
        X, Y = np.meshgrid(xs, ys)
        inside = (X - r[0]) ** 2 + (Y - r[1]) ** 2 <= rho * rho
        if not inside.any():
            return 0.0
        H = d.heights[j0 : j1 + 1, i0 : i1 + 1]
        above = H - (a + gx * (X - r[0]) + gy * (Y - r[1]))
        return max(0.0, float(np.max(above[inside])))

    def update(self) -> list[EventRecord]:
        sim = self.sim
        if sim.status.get(self.spec.body) != "free" or not self.events:
            return []
        r, _, R, _ = body_pose_E(sim, self.site, self.spec.body)
        o = STATE_SIZE * sim.body_index(self.spec.body)
        cg_E = self.site.position_E(sim.t, sim.y[o : o + 3])
        pads_E = r + self.pads_B @ R.T
        h = self._heights(pads_E[:, 0], pads_E[:, 1])
        value = float(np.max(h - (pads_E[:, 2] - cg_E[2])))
        out: list[EventRecord] = []
        for ev in self.events:
            out += sim.set_contact_height(ev, value)
        return out

    def _on_event(self, rec: EventRecord) -> None:
        if rec.name in self.events and self.touchdown is None:
            self.touchdown = self.judge(rec.time_s)

    def judge(self, t_s: float) -> Touchdown:
        """Touchdown verdict at the contact instant (docs/hda_descent.md):

        * velocity of the c.g. relative to the ground in E: vertical ``-v_z``, horizontal
          ``|v_xy|``; tilt = angle between the body's up axis (the thrust axis of its descent
          engines, -x_B by default) and the E vertical;
        * slope = atan |g| of the least-squares plane ``z = a + g . d`` through the terrain
          heights under the pads; largest rock = the largest height of the true DEM's nodes
          above that plane within the disk of radius ``pad_ring_radius_m`` under the lander;
        * safe when every value is within ``landing_gear.limits``.
        """
        sim, sp = self.sim, self.spec
        r, v, R, _ = body_pose_E(sim, self.site, sp.body)
        pads_E = r + self.pads_B @ R.T
        h = self._heights(pads_E[:, 0], pads_E[:, 1])
        A = np.column_stack([np.ones(len(h)), pads_E[:, 0] - r[0], pads_E[:, 1] - r[1]])
        a, gx, gy = np.linalg.lstsq(A, h, rcond=None)[0]
        slope = math.degrees(math.atan(math.hypot(gx, gy)))
        rock = self._largest_rock_m(r, float(a), float(gx), float(gy))
        up_B_E = R @ self.up_B
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(up_B_E[2])))))
        vz, vh = float(-v[2]), float(math.hypot(v[0], v[1]))
        lim = sp.limits
        reasons = []
        if vz > lim.vertical_speed_mps:
            reasons.append(f"vertical speed {vz:.2f} > {lim.vertical_speed_mps} m/s")
        if vh > lim.horizontal_speed_mps:
            reasons.append(f"horizontal speed {vh:.2f} > {lim.horizontal_speed_mps} m/s")
        if tilt > lim.tilt_deg:
            reasons.append(f"tilt {tilt:.1f} > {lim.tilt_deg} deg")
        if slope > lim.slope_deg:
            reasons.append(f"slope {slope:.1f} > {lim.slope_deg} deg")
        if rock > lim.rock_height_m:
            reasons.append(f"rock {rock:.2f} > {lim.rock_height_m} m")
        on_dem = bool(self.dem.contains(r[0], r[1]))
        return Touchdown(t_s, r.copy(), vz, vh, tilt, slope, rock, on_dem, not reasons, reasons)

    def summary(self) -> dict[str, Any] | None:
        td = self.touchdown
        if td is None:
            return None
        return {"time_s": td.time_s, "position_E_m": [float(x) for x in td.position_E_m],
                "velocity_mps": td.velocity_mps,
                "horizontal_velocity_mps": td.horizontal_velocity_mps, "tilt_deg": td.tilt_deg,
                "slope_deg": td.slope_deg, "max_rock_height_m": td.max_rock_height_m,
                "distance_to_target_m": float(math.hypot(td.position_E_m[0],
                                                         td.position_E_m[1])),
                "on_dem": td.on_dem, "safe": td.safe, "reasons": td.reasons}


class HdaPlant:
    """The plant units of the descent, built from the scenario: terrain contact, lidar, engines
    (each None when the scenario has no such section)."""

    def __init__(self, sim: Simulator, site: SiteFrame, dem: Dem,
                 contact: TerrainContact | None, lidar: LidarUnit | None,
                 engine: EngineUnit | None) -> None:
        self.sim, self.site, self.dem = sim, site, dem
        self.contact, self.lidar, self.engine = contact, lidar, engine

    @classmethod
    def build(cls, sim: Simulator) -> HdaPlant | None:
        """None without a ``terrain`` section (the schema requires one for a lidar, a powered
        descent or a terrain contact)."""
        sc = sim.model.scenario
        if sc.terrain is None:
            return None
        site = site_frame_from_scenario(sc, float(sim.model.ep[EP_OMEGA]))
        dem = dem_from_spec(sc.terrain, sc.base_dir)
        eng = sc.descent_engines
        engine = EngineUnit(sim, eng) if eng is not None else None
        contact = None
        if sc.landing_gear is not None:
            up = (tuple(eng.thrust_axis_B) if eng is not None
                  and eng.body == sc.landing_gear.body else (-1.0, 0.0, 0.0))
            contact = TerrainContact(sim, sc.landing_gear, site, dem, up)
        lidar = LidarUnit(sim, sc.sensors.lidar, site, dem) if sc.sensors.lidar else None
        return cls(sim, site, dem, contact, lidar, engine)

    def frame_start(self) -> None:
        """Keep the contact heights current (may fire the touchdown event)."""
        if self.contact is not None:
            self.contact.update()

    def lidar_due(self, k: int, every: int) -> bool:
        lu = self.lidar
        return (lu is not None and every > 0 and k % every == 0 and lu.available()
                and lu.powered())

    def lidar_frame(self) -> np.ndarray:
        """Points (sensor frame) of a lidar frame taken now from the true pose, rounded to
        float32 as the PointCloud2 message carries them (so hazard detection sees the same
        numbers in batch and SIL)."""
        assert self.lidar is not None
        f = lidar_frame_from_truth(self.lidar.lidar, self.dem, self.lidar.truth())
        assert f is not None
        return np.asarray(f.points_S, dtype=np.float32).astype(np.float64)


def lander_mass_props(sim: Simulator, body: str) -> tuple[float, list[float]]:
    """The body's own mass and inertia diagonal (without stowed parts): what the descent
    flight software is configured with (the lander after heat-shield jettison)."""
    b = sim.model.bodies[sim.body_index(body)]
    return float(b.props.mass_kg), [float(x) for x in np.diag(b.props.inertia_B_kg_m2)]


__all__ = ["BodySensor", "EngineUnit", "HdaPlant", "LidarUnit", "TerrainContact", "Touchdown",
           "body_pose_E", "lander_mass_props", "lidar_frame_from_truth",
           "site_frame_from_scenario", "terrain_height_m"]
