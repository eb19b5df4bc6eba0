"""The simulated quadruped with faulty joints, in plain numpy (no torch).

One control step = ``action_repeat`` PD substeps at ``sim_hz`` (eq. 8):
``tau = kp (q* - q) - kd dq``, clipped to the torque limits. How each motor acts
comes from the fault's kinds (``Fault.actuation``): a stuck joint is held at its angle
and ignores its command, a free one gets no torque, a weak one a cut torque limit.

``QuadrupedWorld`` holds all of that, the fault's onset, the state and the rewards, once;
an engine fills in its few hooks (build the world, place the robot, read the joints, apply
torques, hold the locked joints, advance, observe). ``QuadrupedSim`` is the PyBullet engine
(the one the paper trains in); ``pipeline.world.mujoco_sim.MujocoSim`` the MuJoCo one, for
sim-to-sim checks. ``make_sim`` picks by ``SimConfig.engine``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pipeline.world.quiet import quiet_fd

with quiet_fd(2):  # the build-time line pybullet's C module prints on import
    import pybullet
import pybullet_data
from pybullet_utils import bullet_client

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
        self._tau = np.zeros(int(self.driven.sum()))
        self._actuated()

    def _substep(self, q_cmd: np.ndarray) -> float:
        """One PD substep; returns |tau * qdot| * dt summed over the driven joints (J)."""
        # The hot loop: no np.clip (slow on 12 numbers).
        robot, driven, limit = self.robot, self.driven, self.torque_limit
        q_raw, dq_raw = self._joint_state()
        sign = robot.joint_sign
        q = sign * q_raw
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
        q, dq = robot.to_paper(seen.q_raw), robot.to_paper(seen.dq_raw)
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


class QuadrupedSim(QuadrupedWorld):
    """The PyBullet engine (the paper's simulator): a stuck joint is held by a stiff position
    motor at its angle."""

    def _build(self) -> None:
        """A fresh PyBullet world with the ground and the robot."""
        config = self.config
        with quiet_fd(1):  # the argv[0]= line of every connect
            self.p = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        cid = self.p._client
        self._get_joint_states = functools.partial(pybullet.getJointStates, physicsClientId=cid)
        self._set_motors = functools.partial(pybullet.setJointMotorControlArray, physicsClientId=cid)
        self._step_simulation = functools.partial(pybullet.stepSimulation, physicsClientId=cid)
        self.p.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.p.setTimeStep(1.0 / config.sim_hz)
        self.p.setGravity(0, 0, -9.81)
        if self.robot.solver:
            self.p.setPhysicsEngineParameter(**dict(self.robot.solver))
        self.ground = self._make_ground()
        self.body = self.p.loadURDF(self.robot.urdf, [0, 0, self.robot.base_height],
                                    flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        self._index_links()
        for link in self.feet:
            self.p.changeDynamics(self.body, link, lateralFriction=config.friction)
        self.p.changeDynamics(self.ground, -1, lateralFriction=config.friction)

    def _make_ground(self) -> int:
        if self.config.terrain == "flat":
            return self.p.loadURDF("plane.urdf")
        n, cell = 256, 0.05
        heights = self.rng.uniform(0.0, self.config.rough_amplitude, size=(n, n))
        heights[n // 2 - 6: n // 2 + 6, n // 2 - 6: n // 2 + 6] = 0.0  # a flat spawn patch
        shape = self.p.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD, meshScale=[cell, cell, 1.0],
            heightfieldData=heights.ravel().tolist(), numHeightfieldRows=n,
            numHeightfieldColumns=n)
        ground = self.p.createMultiBody(0, shape)
        # PyBullet centres a heightfield on its mid-height; put the spawn patch at z = 0.
        self.p.resetBasePositionAndOrientation(ground, [0, 0, self.config.rough_amplitude / 2],
                                               [0, 0, 0, 1])
        return ground

    def _index_links(self) -> None:
        by_joint, by_link = {}, {}
        for j in range(self.p.getNumJoints(self.body)):
            info = self.p.getJointInfo(self.body, j)
            by_joint[info[1].decode()] = j
            by_link[info[12].decode()] = j
        missing = [n for n in self.robot.urdf_joint_names if n not in by_joint]
        if missing:
            raise ValueError(f"URDF {self.robot.urdf} lacks joints {missing}")
        self.joints = [by_joint[n] for n in self.robot.urdf_joint_names]
        self.feet = [by_link[n] for n in self.robot.foot_links]
        self.trunk_links = {-1} | {by_link[n] for n in self.robot.base_link_names if n in by_link}
        self._foot_slot = {link: i for i, link in enumerate(self.feet)}
        # Default velocity motors would fight the torques; switch them off once.
        self.p.setJointMotorControlArray(self.body, self.joints, pybullet.VELOCITY_CONTROL,
                                         forces=[0.0] * NUM_JOINTS)

    def _place(self, q_urdf: np.ndarray) -> None:
        p, robot = self.p, self.robot
        p.resetBasePositionAndOrientation(self.body, [0, 0, robot.base_height], [0, 0, 0, 1])
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
        for j, qj in zip(self.joints, q_urdf):
            p.resetJointState(self.body, j, qj, 0.0)
        # Every joint not held by a position motor gets its default velocity motor switched
        # off (a joint locked in the last episode keeps its position motor otherwise).
        unlocked = [j for j, lock in zip(self.joints, self.locked) if not lock]
        p.setJointMotorControlArray(self.body, unlocked, pybullet.VELOCITY_CONTROL,
                                    forces=[0.0] * len(unlocked))

    def _actuated(self) -> None:
        self._driven_joints = [j for j, d in zip(self.joints, self.driven) if d]

    def _joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = self._get_joint_states(self.body, self.joints)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def _drive(self, tau_urdf: np.ndarray) -> None:
        self._set_motors(self.body, self._driven_joints, pybullet.TORQUE_CONTROL, forces=tau_urdf)

    def _advance(self) -> None:
        self._step_simulation()

    def _hold_locked(self, q_urdf: np.ndarray) -> None:
        """A stiff position motor on every locked joint, at its angle in ``q_urdf``."""
        for j, qj, lock in zip(self.joints, q_urdf, self.locked):
            if lock:
                self.p.setJointMotorControl2(self.body, j, pybullet.POSITION_CONTROL, targetPosition=qj,
                                             targetVelocity=0.0, force=STUCK_FORCE, positionGain=1.0,
                                             velocityGain=1.0)

    def _observe(self) -> Observed:
        p = self.p
        pos, quat = p.getBasePositionAndOrientation(self.body)
        lin, ang = p.getBaseVelocity(self.body)
        rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        q_raw, dq_raw = self._joint_state()
        contact = np.zeros(4)
        others: set[int] = set()
        trunk_hit = False
        for c in p.getContactPoints(bodyA=self.body, bodyB=self.ground):
            link, force = c[3], c[9]
            slot = self._foot_slot.get(link)
            if slot is not None:
                contact[slot] += force
            else:
                others.add(link)
                trunk_hit |= link in self.trunk_links
        feet = p.getLinkStates(self.body, self.feet, computeLinkVelocity=1)
        feet_vel = np.array([f[6][:2] for f in feet])
        # Forward kinematics at the current joint state (the cached link state above lags a
        # substep, about 1 mm).
        foot_pos = np.array([f[4] for f in p.getLinkStates(self.body, self.feet,
                                                            computeForwardKinematics=1)]).reshape(-1)
        return Observed(pos=np.array(pos), rot=rot, rpy=np.array(p.getEulerFromQuaternion(quat)),
                        lin=np.array(lin), ang=np.array(ang), q_raw=q_raw, dq_raw=dq_raw,
                        foot_force=contact, trunk_hit=trunk_hit, body_contacts=len(others),
                        foot_vel_xy=feet_vel, foot_pos=foot_pos)

    def close(self) -> None:
        try:
            self.p.disconnect()
        except pybullet.error:
            pass


ENGINES = ("pybullet", "mujoco")
"""The physics engines a sim can run on (``SimConfig.engine``)."""


def make_sim(robot: RobotSpec, config: SimConfig = SimConfig(), **kwargs) -> QuadrupedWorld:
    """The sim of ``config.engine``; MuJoCo loads only when asked for (an optional extra)."""
    if config.engine == "pybullet":
        return QuadrupedSim(robot, config, **kwargs)
    if config.engine == "mujoco":
        from pipeline.world.mujoco_sim import MujocoSim

        return MujocoSim(robot, config, **kwargs)
    raise ValueError(f"unknown engine {config.engine!r}; valid choices: {', '.join(ENGINES)}")
