"""The simulated quadruped with faulty joints, engine-neutral, in plain numpy (no torch).

One control step = ``action_repeat`` PD substeps at ``sim_hz`` (eq. 8):
``tau = kp (q* - q) - kd dq``, clipped to the torque limits. How each motor acts
comes from the fault's kinds (``Fault.actuation``): a stuck joint is held at its angle
and ignores its command, a free one gets no torque, a weak one a cut torque limit.

``QuadrupedWorld`` holds all of that, the fault's onset, the state and the rewards, once;
an engine fills in its few hooks (build the world, place the robot, read the joints, apply
torques, hold the locked joints, advance, observe), each in its own file:
``pipeline/world/pybullet_sim.py`` (the paper's) and ``pipeline/world/mujoco_sim.py``.
``pipeline/world/sim.py`` is the engine registry (``ENGINES``, ``make_sim``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.world import keys
from pipeline.world.faults import Actuation, Fault
from pipeline.world.rewards import RewardParams, reward_terms, total_reward
from pipeline.world.robots import JOINT_NAMES, NUM_JOINTS, RobotSpec

TERRAINS = ("flat", "rough")
STUCK_FORCE = 1000.0
"""Force (N m) of the motor that holds a stuck joint; far above any leg torque."""
ONSET_LOCKS = ("current", "stated")
"""Where a stuck joint locks at a mid-episode onset: its angle then, or the fault's stated one
(the position motor drives it there at STUCK_FORCE)."""
CONTACT_FORCE = 1.0
"""Normal force (N) above which a foot counts as touching down."""
MAX_LIN_VEL = 50.0
MAX_JOINT_VEL = 500.0


@dataclass(frozen=True)
class SimConfig:
    sim_hz: float = 1000.0
    action_repeat: int = 20
    terrain: str = "flat"
    rough_amplitude: float = 0.04
    """Peak-to-peak height of the rough heightfield (m)."""
    max_tilt: float = 0.8
    """|roll| or |pitch| beyond this (rad) ends the episode."""
    settle_time: float = 0.3
    """Seconds of PD on the standing pose after a reset, before t = 0."""
    friction: float = 1.0
    command_ramp: bool = False
    """Ramp each control step's command linearly from the previous one over the substeps,
    as the deploy loop's interpolation to the motor rate does (``pipeline.deploy``);
    False holds it over the step (a zero-order hold, the paper's training setting)."""
    engine: str = "pybullet"
    """The physics engine (``ENGINES``): pybullet (training, every figure) or mujoco (sim-to-sim)."""

    @property
    def control_dt(self) -> float:
        return self.action_repeat / self.sim_hz


def interpolate(previous: np.ndarray, target: np.ndarray, substeps: int) -> np.ndarray:
    """(substeps, n) commands ramping from ``previous`` to ``target``: the last row is ``target``."""
    frac = np.arange(1, substeps + 1, dtype=np.float64)[:, None] / substeps
    return previous[None, :] + frac * (np.asarray(target) - previous)[None, :]


class QuadrupedWorld:
    """A robot on the ground; ``reset`` then ``step(q_cmd)`` returns numpy arrays by key.

    Engine-neutral: the fault and its onset, the PD substeps, the state, the rewards and the
    episode's end. An engine subclass implements the hooks below the ``engine hooks`` line.
    """

    def __init__(self, robot: RobotSpec, config: SimConfig = SimConfig(), *, seed: int = 0,
                 reward_params: RewardParams = RewardParams()):
        if config.terrain not in TERRAINS:
            raise ValueError(f"unknown terrain {config.terrain!r}; valid choices: {', '.join(TERRAINS)}")
        self.robot, self.config, self.reward_params = robot, config, reward_params
        self.rng = np.random.default_rng(seed)
        self._build()
        self.broken = False
        self.fault = self.episode_fault = Fault()
        self._pending: tuple[Fault, float] | None = None
        self._onset_lock = "current"
        self.onset_step: int | None = None
        self._actuate(self.fault.actuation(robot))
        self.target_vel = np.zeros(2)
        self.target_yaw = 0.0

    # -- episode --------------------------------------------------------------------------
    def reset(self, fault: Fault = Fault(), *, target_vel=(0.5, 0.0), target_yaw: float = 0.0,
              onset: float | None = None, onset_lock: str = "current"):
        """Place the robot standing, lock ``fault``'s joints, settle; return the first state.

        With ``onset`` (seconds into the episode) the robot starts healthy and ``fault`` strikes
        at the first control step at or after it (``strike``): a stuck joint then locks at the
        angle it has at that moment (``onset_lock`` current: a locked motor stops where it is)
        or is driven to the fault's stated one (stated). ``onset_step`` is that step's index once
        it has struck."""
        if onset_lock not in ONSET_LOCKS:
            raise ValueError(f"unknown onset_lock {onset_lock!r}; valid: {', '.join(ONSET_LOCKS)}")
        self._onset_lock = onset_lock
        if self.broken:  # a blown-up world may keep NaNs through resets: start a new one
            self.close()
            self._build()
            self.broken = False
        robot = self.robot
        self.episode_fault, self.onset_step = fault, None
        self._pending = (fault, float(onset)) if onset is not None and fault.joints else None
        if self._pending is not None:
            fault = Fault()
        self.fault = fault
        self.target_vel = np.asarray(target_vel, dtype=np.float64)
        self.target_yaw = float(target_yaw)
        self._actuate(fault.actuation(robot))
        q_urdf = robot.to_urdf(self.q_hold)
        self._place(q_urdf)
        self._hold_locked(q_urdf)
        for _ in range(int(self.config.settle_time * self.config.sim_hz)):
            self._substep(self.q_hold)
        self.t = 0.0
        out = self._state()
        out[keys.Q_CMD] = self.q_hold.copy()
        self._last_cmd = np.clip(self.q_hold, robot.joint_lower, robot.joint_upper)  # the ramp's start
        out[keys.REWARD_TERMS] = np.zeros(6)
        out[keys.REWARD] = 0.0
        return out

    def _actuate(self, act: Actuation) -> None:
        """How the motors act from now on: the hot loop reads these, and ``applied_torque``
        is zero until the first substep."""
        self.driven, self.locked, self.torque_limit, self.q_hold = (act.driven, act.locked,
                                                                    act.torque_limit, act.start_q)
        self.angle_offset = act.angle_offset
        self._tau = np.zeros(int(self.driven.sum()))
        self._actuated()

    def _substep(self, q_cmd: np.ndarray) -> float:
        """One PD substep; returns |tau * qdot| * dt summed over the driven joints (J)."""
        # The hot loop: no np.clip (slow on 12 numbers).
        robot, driven, limit = self.robot, self.driven, self.torque_limit
        q_raw, dq_raw = self._joint_state()
        sign = robot.joint_sign
        q = sign * q_raw + self.angle_offset  # what the encoders report
        dq = sign * dq_raw
        tau = robot.kp * (q_cmd - q) - robot.kd * dq
        tau = np.minimum(np.maximum(tau, -limit), limit)[driven]
        self._drive(sign[driven] * tau)
        self._advance()
        self._tau = tau
        return float(np.abs(tau * dq[driven]).sum()) / self.config.sim_hz

    def strike(self) -> Fault:
        """The pending fault strikes now: stuck joints lock at their current angle (their hold
        takes them over), the others change as their kind says. Returns the fault as it struck
        (stuck values: the angles at onset)."""
        fault, _ = self._pending
        self._pending = None
        q = self.robot.joint_sign * self._joint_state()[0]
        here = self._onset_lock == "current"
        values = tuple(float(q[JOINT_NAMES.index(j)]) if k == "stuck" and here else v
                       for j, v, k in zip(fault.joints, fault.values, fault.kinds))
        struck = Fault(fault.joints, values, fault.kinds)
        previous_q = self.q_hold
        self._actuate(struck.actuation(self.robot))
        self.q_hold = np.where(self.locked, self.q_hold, previous_q)
        self._hold_locked(self.robot.to_urdf(self.q_hold))
        self.fault = struck
        self.onset_step = int(round(self.t / self.config.control_dt))  # the steps done before it
        return struck

    @property
    def applied_torque(self) -> np.ndarray:
        """(12,) the torque each motor applied in the last substep (N m, paper convention): 0 for
        a joint that is not driven (stuck joints are held by their hold instead)."""
        out = np.zeros(NUM_JOINTS)
        out[self.driven] = self._tau
        return out

    def step(self, q_cmd: np.ndarray) -> dict[str, np.ndarray]:
        """Run one control step with joint command q* (paper convention).

        ``q_cmd`` is (12,), held over the step (or ramped to, with ``command_ramp``), or
        (action_repeat, 12), one row per substep (as the deploy loop sends).
        """
        rows = np.asarray(q_cmd, dtype=np.float64).reshape(-1, NUM_JOINTS)
        repeat = self.config.action_repeat
        if len(rows) not in (1, repeat):
            raise ValueError(f"q_cmd has {len(rows)} rows; valid: 1 or action_repeat ({repeat})")
        rows = np.clip(rows, self.robot.joint_lower, self.robot.joint_upper)
        if self._pending is not None and self.t >= self._pending[1] - 1e-9:
            self.strike()
        target = rows[-1]
        if self.config.command_ramp and len(rows) == 1:
            rows = interpolate(self._last_cmd, target, repeat)
        self._last_cmd = target
        energy = 0.0
        for i in range(repeat):
            energy += self._substep(rows[i if len(rows) > 1 else 0])
        q_cmd = rows[-1]
        self.t += self.config.control_dt
        out = self._state()
        out[keys.Q_CMD] = np.where(self.locked, self.q_hold, q_cmd)
        terms = reward_terms(
            target_vel=self.target_vel, base_vel_xy=out["_world_vel"][:2], rpy=out[keys.BASE_RPY],
            target_yaw=self.target_yaw, feet_vel_xy=out["_feet_vel_xy"], energy=energy,
            body_contacts=out["_body_contacts"], feet_contact=out[keys.FOOT_CONTACT],
            params=self.reward_params)
        if out[keys.UNSTABLE] or not np.all(np.isfinite(terms)):
            self.broken = True
            out[keys.UNSTABLE] = out["fell"] = True
            terms = np.zeros(6)
        out[keys.REWARD_TERMS] = terms
        out[keys.REWARD] = total_reward(terms)
        return out

    # -- state ------------------------------------------------------------------------------
    def _state(self) -> dict[str, np.ndarray]:
        robot = self.robot
        seen = self._observe()
        pos, rot, rpy, lin, ang = seen.pos, seen.rot, seen.rpy, seen.lin, seen.ang
        q, dq = robot.to_paper(seen.q_raw) + self.angle_offset, robot.to_paper(seen.dq_raw)  # as reported
        unstable = not (np.all(np.isfinite(lin)) and np.all(np.isfinite(q)) and np.all(np.isfinite(pos))
                        and np.abs(lin).max() < MAX_LIN_VEL and np.abs(dq).max() < MAX_JOINT_VEL)
        fell = seen.trunk_hit or abs(rpy[0]) > self.config.max_tilt or abs(rpy[1]) > self.config.max_tilt
        out = {
            keys.BASE_LIN_VEL: rot.T @ lin,
            keys.BASE_RPY: rpy,
            keys.BASE_ANG_VEL: rot.T @ ang,
            keys.JOINT_POS: q,
            keys.JOINT_VEL: dq,
            keys.FOOT_CONTACT: (seen.foot_force > CONTACT_FORCE).astype(np.float64),
            keys.BASE_POS: np.array(pos),
            keys.FOOT_POS: seen.foot_pos,
            "_world_vel": lin,
            "_feet_vel_xy": seen.foot_vel_xy,
        }
        if unstable:  # report zeros, never NaN, and let the caller end the episode
            out = {k: np.zeros_like(v, dtype=np.float64) for k, v in out.items()}
        out.update({keys.TARGET_VEL: self.target_vel.copy(), keys.UNSTABLE: bool(unstable),
                    "fell": bool(fell or unstable), "_body_contacts": seen.body_contacts})
        return out

    # -- engine hooks -----------------------------------------------------------------------
    def _build(self) -> None:
        """A fresh world with the ground and the robot."""
        raise NotImplementedError

    def _place(self, q_urdf: np.ndarray) -> None:
        """The robot standing at ``robot.base_height`` with joints at ``q_urdf``, at rest."""
        raise NotImplementedError

    def _actuated(self) -> None:
        """``driven`` / ``locked`` / ``q_hold`` changed (a reset or a strike)."""

    def _joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq) of the 12 joints in the URDF's convention and ``JOINT_NAMES`` order."""
        raise NotImplementedError

    def _drive(self, tau_urdf: np.ndarray) -> None:
        """Torques (URDF convention) on the driven joints for the next substep."""
        raise NotImplementedError

    def _hold_locked(self, q_urdf: np.ndarray) -> None:
        """Hold every locked joint at its angle in ``q_urdf`` (URDF convention) from now on."""
        raise NotImplementedError

    def _advance(self) -> None:
        """One physics substep of 1 / ``sim_hz`` s."""
        raise NotImplementedError

    def _observe(self) -> Observed:
        """What the state is made of, read from the engine."""
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError


@dataclass
class Observed:
    """An engine's reading of the robot: base pose and velocities in the world frame (of the
    base's centre of mass, as PyBullet reports a base), joints in the URDF's convention,
    feet and contacts."""

    pos: np.ndarray
    rot: np.ndarray
    """Base orientation as a 3x3 rotation matrix (body to world)."""
    rpy: np.ndarray
    lin: np.ndarray
    ang: np.ndarray
    q_raw: np.ndarray
    dq_raw: np.ndarray
    foot_force: np.ndarray
    """(4,) the normal force on each foot from the ground (N)."""
    trunk_hit: bool
    body_contacts: int
    """Links other than the feet touching the ground."""
    foot_vel_xy: np.ndarray
    foot_pos: np.ndarray
    """(12,) each foot's position (the foot link's origin), world frame."""
