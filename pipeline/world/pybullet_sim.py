"""The PyBullet engine of ``QuadrupedWorld`` (the paper's simulator, every figure's)."""

from __future__ import annotations

import functools

import numpy as np

from pipeline.world.quiet import quiet_fd

with quiet_fd(2):  # the build-time line pybullet's C module prints on import
    import pybullet
import pybullet_data
from pybullet_utils import bullet_client

from pipeline.world.robots import NUM_JOINTS
from pipeline.world.world import STUCK_FORCE, Observed, QuadrupedWorld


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
