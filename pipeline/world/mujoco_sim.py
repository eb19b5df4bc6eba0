"""The MuJoCo engine of ``pipeline.world.sim``: the same robot from the same URDF, for
sim-to-sim checks of a policy trained in PyBullet (``--engine mujoco``).

The robot is compiled from the URDF the PyBullet sim loads (MuJoCo reads URDF; the visual
meshes are dropped, the collision shapes kept, fixed links kept as bodies so the feet exist).
A free joint gives it its floating base; only the feet and links touch the floor (no
self-collision, as in PyBullet without ``URDF_USE_SELF_COLLISION``). The PD law, gains,
torque limits, substeps, state and rewards are ``QuadrupedWorld``'s, so the two engines
differ only in what ``docs/sim2sim.md`` lists: the contact model, the friction cone, the
solver, and how a stuck joint is held.

A stuck joint is held by an equality constraint on that joint (``mjEQ_JOINT``, one per joint,
inactive until a fault locks it, its angle set at lock time): MuJoCo's solver holds it as a
constraint, stiff and implicit, where a stiff explicit PD at 1 kHz would ring. The PyBullet
sim uses a position motor of 1000 N m; both hold within the same tolerance (tested).

``mujoco`` is an optional extra (``pip install -e '.[sim2sim]'``; ``make test`` installs it).
"""

from __future__ import annotations

import re

import numpy as np

from pipeline.world.errors import BadInput
from pipeline.world.robots import NUM_JOINTS
from pipeline.world.world import Observed, QuadrupedWorld

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
FLOOR_CONTYPE, FLOOR_CONAFFINITY = 1, 2
"""Robot geoms collide with the floor and never with each other."""
HOLD_SOLREF = (0.002, 1.0)
"""The stuck joints' constraint: a 2 ms time constant, critically damped (MuJoCo's default
0.02 s lets a loaded knee sag by several hundredths of a radian)."""


def require_mujoco() -> None:
    """``BadInput`` naming the extra to install when mujoco is missing."""
    _import_mujoco()


def _import_mujoco():
    try:
        import mujoco
    except ImportError:
        raise BadInput("the MuJoCo engine needs the mujoco package; valid: pip install -e '.[sim2sim]' "
                       "(make test installs it), or --engine pybullet") from None
    return mujoco


def compile_robot(robot, sim_hz: float, friction: float):
    """(MjModel, MjSpec) of ``robot``'s URDF on a flat floor: a free base, a disabled joint
    equality per joint for stuck faults, ``1 / sim_hz`` s steps."""
    mujoco = _import_mujoco()
    with open(robot.urdf) as f:
        text = f.read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)  # meshes MuJoCo need not load
    text = re.sub(r"<mujoco>.*?</mujoco>", "", text, flags=re.S)  # a URDF's own MuJoCo block (Lite3's)
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler discardvisual="true" fusestatic="false"/>'
                  r"</mujoco>", text, count=1)
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as err:
        raise BadInput(f"MuJoCo cannot read {robot.urdf}: {str(err).splitlines()[0]}") from None
    root = spec.worldbody.first_body()
    root.add_freejoint()
    for geom in _geoms(spec.worldbody):
        geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
        geom.friction = [friction, 0.005, 0.0001]
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1],
                            contype=FLOOR_CONTYPE, conaffinity=FLOOR_CONAFFINITY,
                            friction=[friction, 0.005, 0.0001])
    spec.option.timestep = 1.0 / sim_hz
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for name in robot.urdf_joint_names:
        eq = spec.add_equality()
        eq.type, eq.objtype, eq.name1 = mujoco.mjtEq.mjEQ_JOINT, mujoco.mjtObj.mjOBJ_JOINT, name
        eq.active = False
        eq.solref = list(HOLD_SOLREF)
    return spec.compile(), spec


def _geoms(body):
    """Every geom of ``body``'s subtree."""
    yield from body.geoms
    for child in body.bodies:
        yield from _geoms(child)


class MujocoSim(QuadrupedWorld):
    """The MuJoCo engine: the same robot, PD law and rewards as ``QuadrupedSim``."""

    def _build(self) -> None:
        if self.config.terrain != "flat":
            raise BadInput(f"terrain {self.config.terrain!r} has no MuJoCo world yet; valid: --terrain flat "
                           "with --engine mujoco")
        mujoco = self._mj = _import_mujoco()
        self.model, _ = compile_robot(self.robot, self.config.sim_hz, self.config.friction)
        self.data = mujoco.MjData(self.model)
        m, obj = self.model, mujoco.mjtObj
        joints = [mujoco.mj_name2id(m, obj.mjOBJ_JOINT, n) for n in self.robot.urdf_joint_names]
        missing = [n for n, j in zip(self.robot.urdf_joint_names, joints) if j < 0]
        if missing:
            raise ValueError(f"URDF {self.robot.urdf} lacks joints {missing}")
        self._qpos = np.array([m.jnt_qposadr[j] for j in joints])
        self._dof = np.array([m.jnt_dofadr[j] for j in joints])
        self._base = mujoco.mj_name2id(m, obj.mjOBJ_BODY, self.robot.base_link_names[0])
        feet = [mujoco.mj_name2id(m, obj.mjOBJ_BODY, n) for n in self.robot.foot_links]
        self._feet = np.array(feet)
        self._foot_slot = {b: i for i, b in enumerate(feet)}
        trunk = {mujoco.mj_name2id(m, obj.mjOBJ_BODY, n) for n in self.robot.base_link_names}
        self._trunk = trunk - {-1}
        self._floor = mujoco.mj_name2id(m, obj.mjOBJ_GEOM, "floor")
        self._force = np.zeros(6)
        self._vel = np.zeros(6)

    def _place(self, q_urdf: np.ndarray) -> None:
        mujoco, m, d = self._mj, self.model, self.data
        mujoco.mj_resetData(m, d)
        # The base's centre of mass at base_height, as PyBullet places a base.
        d.qpos[:3] = np.array([0.0, 0.0, self.robot.base_height]) - m.body_ipos[self._base]
        d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        d.qpos[self._qpos] = q_urdf
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)

    def _joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.data.qpos[self._qpos].copy(), self.data.qvel[self._dof].copy()

    def _drive(self, tau_urdf: np.ndarray) -> None:
        applied = self.data.qfrc_applied
        applied[self._dof] = 0.0
        applied[self._dof[self.driven]] = tau_urdf

    def _hold_locked(self, q_urdf: np.ndarray) -> None:
        for i in range(NUM_JOINTS):
            self.model.eq_data[i, 0] = q_urdf[i]  # mjEQ_JOINT: q1 = polycoef[0] (no second joint)
            self.data.eq_active[i] = bool(self.locked[i])

    def _advance(self) -> None:
        self._mj.mj_step(self.model, self.data)

    def _observe(self) -> Observed:
        mujoco, m, d = self._mj, self.model, self.data
        mujoco.mj_forward(m, d)  # positions, velocities and contacts of the state after the step
        base = self._base
        rot = d.xmat[base].reshape(3, 3).copy()
        com = d.xipos[base].copy()  # PyBullet reports a base at its centre of mass
        # A body's 6D velocity at its centre of mass, world-aligned: (angular, linear).
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, base, self._vel, 0)
        ang, lin = self._vel[:3].copy(), self._vel[3:].copy()
        contact = np.zeros(4)
        others: set[int] = set()
        trunk_hit = False
        for i in range(d.ncon):
            c = d.contact[i]
            if self._floor not in (c.geom1, c.geom2):
                continue
            body = m.geom_bodyid[c.geom2 if c.geom1 == self._floor else c.geom1]
            slot = self._foot_slot.get(int(body))
            if slot is not None:
                mujoco.mj_contactForce(m, d, i, self._force)
                contact[slot] += self._force[0]
            else:
                others.add(int(body))
                trunk_hit |= int(body) in self._trunk
        feet_vel = np.zeros((4, 2))
        for k, body in enumerate(self._feet):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, self._vel, 0)
            feet_vel[k] = self._vel[3:5]
        return Observed(pos=com, rot=rot, rpy=_rpy(rot), lin=lin, ang=ang,
                        q_raw=d.qpos[self._qpos].copy(), dq_raw=d.qvel[self._dof].copy(),
                        foot_force=contact, trunk_hit=trunk_hit, body_contacts=len(others),
                        foot_vel_xy=feet_vel, foot_pos=d.xpos[self._feet].reshape(-1).copy())

    def close(self) -> None:
        self.data = None


def _rpy(rot: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw of a rotation matrix, as PyBullet's ``getEulerFromQuaternion`` gives
    them (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = -np.arcsin(np.clip(rot[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(rot[2, 1], rot[2, 2]), pitch, np.arctan2(rot[1, 0], rot[0, 0])])
