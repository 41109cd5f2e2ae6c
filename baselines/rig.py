"""The flatness controller made ready for a rig: valve lag inverted, delays predicted over, an
observer on the plant model (docs/model.md, "The rig-ready flatness controller").

The rig (``pma_gym.envs.sensing``) adds to the thesis loop: readings of the state ``ds``
samples old, with noise, a pressure offset and ADC steps; a valve whose spool follows the
command through ``dv`` samples of dead time, a first-order lag (tau = 1 / (2 pi f_c)) and a
deadband. All of them are known, deterministic parts of the model, so at control step k:

1. **Observer** on the delayed time line m = k - ds: an extended Kalman filter on the plant
   model, state (p, z, z', b) with b the pressure reading's bias (a random walk that also takes
   up force-model error), fed the effective voltage of each past step (known: the commands are
   buffered and the valve model is deterministic). ``observer="eso"`` instead runs the
   extended-state observer (``baselines.observer``) on the delayed readings and turns its
   disturbance into the same pressure correction.
2. **Predictor** (Smith-predictor-like): the plant model stepped from the estimate of x_m over
   the ds + dv steps whose valve inputs are already decided (the buffered commands through the
   valve model) gives x_{k+dv}, the state when the command of now first reaches the spool.
3. **Flatness law** at that predicted state, with the reference extrapolated dv steps by its
   own derivatives: the effective voltage V the plant should get then.
4. **Lag and deadband inversion**: u = D^-1(V) + tau dD^-1(V)/dt, the derivative taken along
   the model (the law evaluated once more one step later on the predicted trajectory). This
   makes the spool follow D^-1(V) exactly in continuous time: the relative-degree-four design.
5. **Stick hold**: at rest on a resting set point, within ``hold`` encoder steps of it, the
   command is 0 V (the valve closed holds the pressure, the stick the joint) instead of the
   law's noise through the inverted deadband. On a rig the joint's error poles are
   ``RIG_POLES``, faster than the thesis', so that a load step is caught within the delays.

With the ideal rig (exact state in ``info``, no delays, no lag) steps 1, 2 and 4 are identities, 5 is off
and the voltage is ``flatness_voltage`` of the measured state, bit for bit today's controller's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.flatness import KNOWLEDGE, VALVE_INVERSES, flatness_voltage, gains_from_poles
from baselines.observer import Observer
from baselines.readings import ParamsReader
from pma_gym.model.actuator import deadband, lag_factor, lag_mean_weight, lag_step
from pma_gym.model.muscle import resolve_force_law
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.plants import plant_kind, supporting
from pma_gym.validation import check_choice, check_positive

RIG_OBSERVERS = ("ekf", "eso")
#: the EKF's process noise per step (standard deviations of p Pa, z m, z' m/s, f N): docs/model.md 12.2
EKF_PROCESS_NOISE = (100.0, 1e-7, 1e-4, 0.3)
#: the outer loop's error poles on a rig (not the ideal one) for each plant, 1/s (None: the
#: ``poles`` argument): docs/model.md 12.4. The length plant leaves its range at the start with
#: the joint's faster poles
RIG_POLES: dict[str, tuple | None] = {"joint": (-40.0, -40.0, -40.0), "length": None}


def valve_step(u: Any, spool: Any, a: float, w: float, width: float) -> tuple[Any, Any]:
    """(effective voltage of the step, spool at its end) for the spool input u held over a step:
    the lag's exact step and its mean (``pma_gym.model.actuator``), then the deadband, V."""
    mean, spool = lag_step(u, spool, a, w)
    return (deadband(mean, width) if width else mean), spool


def inverse_deadband(v: Any, width: float) -> Any:
    """The spool position that the deadband turns into v: v + width * sign(v), V."""
    return v + width * np.sign(v) if width else v


def extrapolate_reference(ref: Sequence[float], h: float) -> tuple[float, float, float, float]:
    """(yd, yd', yd'', yd''') at t + h from their values at t (Taylor, yd''' held)."""
    r0, r1, r2, r3 = (float(v) for v in ref)
    return (r0 + h * (r1 + h * (0.5 * r2 + h * r3 / 6.0)), r1 + h * (r2 + 0.5 * h * r3), r2 + h * r3, r3)


class RigModel:
    """The controller's model of plant and valve: ``step`` advances (p, z, z') and the spool."""

    def __init__(self, env: Any, params: PMAParams) -> None:
        self.kind = plant_kind(env.plant_kind)
        self.law = resolve_force_law(getattr(env, "force_law", "thesis"))
        valve = env.valve if isinstance(env.valve, str) else "thesis"
        load = self.kind.load_force
        #: a force on the load the model does not know, N (the observer's estimate; 0: none)
        self.force: Any = 0.0
        self.plant = Plant(lambda z, par: load(z, par) + self.force, valve, env.friction, "rk4", self.law)
        # the observer's model: no stick phase (a Jacobian across the Karnopp switch is wrong on
        # both sides); the friction force of a stick is an unknown force like any other
        self.smooth = Plant(self.plant.load, valve, "viscous", "rk4", self.law)
        self.dt, self.substeps = float(env.dt), int(getattr(env, "substeps", 1))
        act = env.valve_dynamics
        self.dead = act.delay
        self.a, self.w = lag_factor(act.bandwidth, self.dt), lag_mean_weight(act.bandwidth, self.dt)
        self.tau = 0.0 if math.isinf(act.bandwidth) else 1.0 / (2.0 * math.pi * act.bandwidth)
        self.width = act.deadband
        self.params = params

    def step(self, x: tuple, spool: Any, u: Any, params: PMAParams | None = None,
             smooth: bool = False) -> tuple[tuple, Any]:
        """((p, z, z') after one step, spool after it) for the spool input u of that step
        (``smooth``: the observer's model, without the stick phase)."""
        v, spool = valve_step(u, spool, self.a, self.w, self.width)
        par = params or self.params
        p, z, zdot = (self.smooth if smooth else self.plant).step(*x, v, par, self.dt, self.substeps)
        return (p, self.inside(z, par), zdot), spool

    def inside(self, z: Any, params: PMAParams) -> Any:
        """z kept 1 um inside the working range, where the model is defined (an estimate or a
        prediction may stray past the joint's straight end, where the load force is not)."""
        lo, hi = self.law.lengths(params)
        return np.clip(z, lo + 1e-6, self.kind.top_length(hi, params) - 1e-6)

    def predict(self, x: tuple, spool: Any, inputs: Sequence[float],
                params: PMAParams | None = None) -> tuple[tuple, Any]:
        """(x, spool) after the steps whose spool inputs are ``inputs`` (the Smith-predictor step)."""
        for u in inputs:
            x, spool = self.step(x, spool, u, params)
        return x, spool

    def acceleration(self, x: tuple, params: PMAParams | None = None) -> Any:
        """The plant's own z'' at x (zero in stick), m/s^2."""
        return self.plant.acceleration(*x, params or self.params)


class PlantEKF:
    """Extended Kalman filter on (p, z, z', f): the plant model with the effective voltage known
    and f an unknown force on the load (a random walk: what the model misses, e.g. a mass it
    was not told of); readings p_meas - offset = p and y_meas = output(z), their noise and ADC
    steps from the sensors (the offset calibrated, as a rig does at atmospheric pressure).

    Process noise (per step, standard deviations): ``q`` = (pressure Pa, length m, rate m/s,
    force N); the defaults are docs/model.md's tuning.
    """

    def __init__(self, model: RigModel, sensors: Any,
                 q: Sequence[float] = EKF_PROCESS_NOISE) -> None:
        self.model = model
        r_p = sensors.pressure_noise ** 2 + sensors.pressure_resolution ** 2 / 12.0
        r_y = sensors.length_noise ** 2 + sensors.length_resolution ** 2 / 12.0
        self.R = np.diag([max(r_p, 1.0), max(r_y, 1e-14)])
        self.Q = np.diag(np.square(np.asarray(q, dtype=float)))
        self.x: np.ndarray | None = None
        self.P = np.zeros((4, 4))

    def start(self, p: float, y_meas: float, params: PMAParams) -> None:
        """At rest at the first reading (offset removed): z from the output, f = 0."""
        z = float(self.model.kind.to_length(y_meas, params))
        self.x = np.array([p, z, 0.0, 0.0])
        self.P = np.diag([5e3, 1e-5, 1e-3, 2.0]) ** 2

    def predict(self, v_spool: float, spool: float, params: PMAParams) -> None:
        """One step with the spool input v_spool (the covariance through the model's Jacobian,
        by differences of one batched step of five columns)."""
        x = self.x
        h = np.array([10.0, 1e-7, 1e-5, 1e-3])
        cols = np.tile(x[:, None], (1, 5))
        cols[[0, 1, 2, 3], [1, 2, 3, 4]] += h
        self.model.force = cols[3]
        (p, z, zd), _ = self.model.step((cols[0], cols[1], cols[2]), spool, v_spool, params, smooth=True)
        self.model.force = float(x[3])
        new = np.stack([p, z, zd])
        jac = np.eye(4)
        jac[:3, :] = (new[:, 1:] - new[:, :1]) / h
        self.x = np.concatenate([new[:, 0], x[3:]])
        self.P = jac @ self.P @ jac.T + self.Q

    def correct(self, p: float, y_meas: float, params: PMAParams) -> None:
        """The update with the readings (pressure with its offset removed)."""
        x = self.x
        out = self.model.kind.output
        dz = 1e-7
        y0 = float(out(x[1], params))
        hm = np.zeros((2, 4))
        hm[0, 0] = 1.0
        hm[1, 1] = (float(out(x[1] + dz, params)) - y0) / dz
        innov = np.array([p - x[0], y_meas - y0])
        s = hm @ self.P @ hm.T + self.R
        gain = self.P @ hm.T @ np.linalg.inv(s)
        self.x = x + gain @ innov
        self.x[1] = self.model.inside(self.x[1], params)
        self.P = (np.eye(4) - gain @ hm) @ self.P
        self.model.force = float(self.x[3])

    @property
    def state(self) -> tuple[float, float, float]:
        return float(self.x[0]), float(self.x[1]), float(self.x[2])


class RigFlatnessController:
    """The flatness controller through the rig's delays and valve (module docstring).

    Args:
        plant: ``"length"`` or ``"joint"``; ``reset(env)`` takes the env's kind.
        poles: the three error poles of the outer loop (as ``FlatnessController``).
        knowledge: ``"oracle"`` (the plant's current ``info["params"]``) or ``"nominal"`` (``params``).
        params: the nominal parameters (default ``PMAParams()``).
        observer: ``"ekf"`` (default) or ``"eso"``; used where the env's sensors are not ideal.
        u_max: output saturation, V; ``reset(env)`` takes the env's.
        process_noise: the EKF's process noise per step, standard deviations of (p Pa, z m,
            z' m/s, f N) (``PlantEKF``).
        rig_poles: the error poles where the readings come from sensors (None: the plant's
            ``RIG_POLES``, for the joint faster than the thesis' so that a load step is caught
            within the rig's delays; for the length plant ``poles``).
        hold: the stick hold, in encoder steps (0: off): where the predicted state is at rest
            (|z'| and |yd'| below the Karnopp threshold ``zdot_thr``) with the output within
            ``hold`` steps of the set point, the command is 0 V (valve closed). Not on the ideal rig.

    ``reset(env)`` reads the rig's known parts from the env: ``env.sensors`` (delay, noise
    figures) and ``env.valve_dynamics`` (dead time, lag, deadband). After each ``act`` the
    estimate of the current state is in ``estimate`` (p, z, z').
    """

    def __init__(self, plant: str = "joint", poles: Sequence[complex] = (-25.0, -25.0, -25.0),
                 knowledge: str = "oracle", params: PMAParams | None = None, observer: str = "ekf",
                 u_max: float = 5.0, process_noise: Sequence[float] = EKF_PROCESS_NOISE,
                 hold: float = 1.0, rig_poles: Sequence[complex] | None = None) -> None:
        self.plant = check_choice("plant", plant, supporting("one_muscle"))
        self.gains = gains_from_poles(poles)
        self.rig_poles = rig_poles
        if rig_poles is not None:
            gains_from_poles(rig_poles)  # bad poles refused here, not at the first reset
        self.knowledge = check_choice("knowledge", knowledge, KNOWLEDGE)
        if params is not None and not isinstance(params, PMAParams):
            raise ValueError(f"params must be a PMAParams or None, got {params!r}")
        self.params = params or PMAParams()
        self.observer = check_choice("observer", observer, RIG_OBSERVERS)
        self.u_max = check_positive("u_max", u_max)
        self.process_noise = tuple(float(check_positive("process_noise", q)) for q in process_noise)
        if len(self.process_noise) != 4:
            raise ValueError(f"process_noise must have 4 entries (p, z, z', f), got {process_noise!r}")
        self.hold = float(hold)
        if not (math.isfinite(self.hold) and self.hold >= 0.0):
            raise ValueError(f"hold must be a finite number of encoder steps >= 0, got {hold!r}")
        self.estimate: tuple[float, float, float] | None = None
        self._model: RigModel | None = None
        self._read_params = ParamsReader()

    def reset(self, env: Any) -> None:
        """Start an episode on ``env`` (its plant, valve, force law, sensors and valve dynamics)."""
        env = getattr(env, "unwrapped", env)
        self._read_params.reset()
        self.plant = check_choice("env.plant_kind", env.plant_kind, supporting("one_muscle"))
        self.u_max = float(env.u_max)
        self.valve = check_choice("env.valve", env.valve, tuple(VALVE_INVERSES))
        self._model = RigModel(env, self.params)
        self.sensors = env.sensors
        self.exact = "ydot" in env.sensors.provides and env.sensors.is_ideal
        self.ds = 0 if self.exact else env.sensors.delay
        poles = self.rig_poles if self.rig_poles is not None else RIG_POLES[self.plant]
        self._gains = self.gains if self.exact or poles is None else gains_from_poles(poles)
        self._cmds: list[float] = []  # the commands sent, oldest first
        self._filter: Any = None
        self._m, self._spool_m = 0, 0.0  # the observer's time step and the spool then
        self.estimate = None

    def _believed(self, info: dict) -> PMAParams:
        return self.params if self.knowledge == "nominal" else self._read_params(info)

    def _spool_input(self, j: int) -> float:
        """The spool's input on step j: the command sent dv steps before (0 V before the start)."""
        i = j - self._model.dead
        return self._cmds[i] if i >= 0 else 0.0

    def _observe(self, info: dict, par: PMAParams, spool_before: float) -> tuple[float, float, float]:
        """The estimate of (p, z, z') at m = max(k - ds, 0) from the readings of step k (the
        readings before step ds are all of the state at rest at t = 0)."""
        model, m = self._model, self._m
        p_m, y_m = float(info["p_meas"]) - self.sensors.pressure_offset, float(info["y_meas"])
        if self.observer == "ekf":
            if self._filter is None:
                self._filter = PlantEKF(model, self.sensors, self.process_noise)
                self._filter.start(p_m, y_m, par)
            elif m > 0:
                self._filter.predict(self._spool_input(m - 1), spool_before, par)
            self._filter.correct(p_m, y_m, par)
            return self._filter.state
        z = float(model.kind.to_length(y_m, par))
        if self._filter is None:
            self._filter = Observer("eso", dt=model.dt, load=model.kind.load, force_law=model.law)
            self._filter.reset(1, np.array([z]))
        z_e, zd_e, acc = (float(np.squeeze(v)) for v in self._filter.update(np.array([z]), p_m, par))
        # the ESO's disturbance d as the force on the load that gives the model's z'' a + d
        model.force = 0.0
        model.force = (acc - float(model.acceleration((p_m, z_e, zd_e), par))) * par.ms
        return p_m, z_e, zd_e

    def voltage(self, info: dict) -> float:
        """The command of this step, V."""
        model, par = self._model, self._believed(info)
        k = len(self._cmds)
        m = max(k - self.ds, 0)
        spool_before = self._spool_m
        if m > self._m:  # the observer's time line moves on a step: so does its spool
            self._spool_m = lag_step(self._spool_input(m - 1), spool_before, model.a, model.w)[1]
            self._m = m
        if self.exact:
            x, zdd = (info["p"], info["z"], info["zdot"]), info["zddot"]
        else:
            x, zdd = self._observe(info, par, spool_before), None
        # over the steps whose spool inputs are decided: to now, then to when u reaches the spool
        now = k - m
        x, spool = model.predict(x, self._spool_m, [self._spool_input(j) for j in range(m, k)], par)
        self.estimate = tuple(float(np.squeeze(v)) for v in x)
        if now + model.dead:
            x, spool = model.predict(x, spool, [self._spool_input(j) for j in range(k, k + model.dead)], par)
            zdd = None
        h = model.dead * model.dt
        ref = info["ref"] if h == 0 else extrapolate_reference(info["ref"], h)
        v_now = self._law(x, zdd, ref, par)
        u = inverse_deadband(v_now, model.width)
        if model.tau:  # the law one step on, the plant driven by v_now meanwhile
            x1 = model.plant.step(*x, v_now, par, model.dt, model.substeps)
            v_next = self._law(x1, None, extrapolate_reference(info["ref"], h + model.dt), par)
            u = u + model.tau * (inverse_deadband(v_next, model.width) - u) / model.dt
        if self.hold and not self.exact and self._stuck(x, ref, par):
            # at rest on the set point: the valve closed holds the pressure and the stick the
            # joint; the law's wanted voltage there is noise, and each of its sign changes is a
            # jump of twice the deadband in the inverted command that breaks the joint loose
            u = 0.0
        u = float(min(max(u, -self.u_max), self.u_max)) if math.isfinite(u) else 0.0  # never NaN
        self._cmds.append(u)
        return u

    def _stuck(self, x: tuple, ref: Sequence[float], par: PMAParams) -> bool:
        """Whether the predicted state is at rest (|z'| below the Karnopp threshold), the reference
        too, and the output within ``hold`` encoder steps of the set point."""
        out = self._model.kind.output
        err = float(out(x[1], par)) - float(out(ref[0], par))
        rest = max(abs(float(np.squeeze(x[2]))), abs(float(ref[1]))) < par.zdot_thr
        return rest and abs(err) < self.hold * self.sensors.length_resolution

    def _law(self, x: tuple, zdd: Any, ref: Sequence[float], par: PMAParams) -> float:
        """The flatness voltage at the state x (z'' the model's where not measured)."""
        if zdd is None:
            zdd = self._model.acceleration(x, par)
        return float(flatness_voltage(*x, zdd, ref, par, self._gains, self._model.kind.load, self.valve,
                                      self.u_max, self._model.law))

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return np.array([self.voltage(info)], dtype=np.float32)


def compare_observers(scenario: str, knowledge: str = "oracle", t_end: float | None = None) -> list[dict]:
    """Each of ``RIG_OBSERVERS`` in the rig-ready controller on ``scenario`` with the realistic
    sensors and valve, and exact state feedback (ideal sensors) through the realistic valve: RMS
    tracking error from 0.5 s and RMS error of the current-state estimate (p, z, z') from 1 s,
    or where the run ended."""
    from pma_gym.scenarios import SCENARIOS, nominal_params

    sc = SCENARIOS[scenario]
    rows = []
    for name in (*RIG_OBSERVERS, "exact state"):
        sensors = "ideal" if name == "exact state" else "realistic"
        env = plant_kind(sc.plant).env_class()(scenario=sc, sensors=sensors, valve_dynamics="realistic")
        kw = {"params": nominal_params(sc)} if knowledge == "nominal" else {}
        ctrl = RigFlatnessController(plant=sc.plant, knowledge=knowledge, observer=name.replace(
            "exact state", "ekf"), **kw)
        obs, info = env.reset(seed=0)
        ctrl.reset(env)
        err, est, done = [], [], False
        while not done and info["t"] < (t_end or sc.duration):
            action = ctrl.act(obs, info)
            if info["t"] >= 1.0:
                est.append(np.subtract(ctrl.estimate, (info["p"], info["z"], info["zdot"])))
            obs, _, done, truncated, info = env.step(action)
            done = done or truncated
            if info["t"] >= 0.5:
                err.append(info["error"])
        ended = info.get("termination_reason")
        e = np.sqrt(np.mean(np.square(est), axis=0))
        rows.append({"observer": name, "rms_error": float(np.sqrt(np.mean(np.square(err)))),
                     "ended": f"{info['t']:.2f} s ({ended})" if ended else "", "rms_p": e[0], "rms_z": e[1],
                     "rms_zdot": e[2]})
    return rows


if __name__ == "__main__":  # python -m baselines.rig SCENARIO [oracle|nominal]
    import sys

    print("| observer | RMS error from 0.5 s | ended | p estimate, Pa | z estimate, um | z' estimate, mm/s |")
    print("|---|---|---|---|---|---|")
    for r in compare_observers(sys.argv[1], *sys.argv[2:3]):
        print(f"| {r['observer']} | {r['rms_error']:.3g} | {r['ended'] or '-'} | {r['rms_p']:.0f} | "
              f"{r['rms_z'] * 1e6:.2f} | {r['rms_zdot'] * 1e3:.3f} |")
