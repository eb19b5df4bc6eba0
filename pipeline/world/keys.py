"""TensorDict key names, in one place. Code reads entries by these names only."""

BASE_LIN_VEL = "base_lin_vel"
BASE_RPY = "base_rpy"
BASE_ANG_VEL = "base_ang_vel"
JOINT_POS = "joint_pos"
JOINT_VEL = "joint_vel"
FOOT_CONTACT = "foot_contact"

# The 37-dim state of section III-C: its parts and their sizes, in concatenation order.
STATE_LAYOUT = (
    (BASE_LIN_VEL, 3),
    (BASE_RPY, 3),
    (BASE_ANG_VEL, 3),
    (JOINT_POS, 12),
    (JOINT_VEL, 12),
    (FOOT_CONTACT, 4),
)
STATE_DIM = sum(n for _, n in STATE_LAYOUT)


def state_slice(name: str) -> slice:
    """Where the part ``name`` lies in the flat state (and at the start of a context transition)."""
    start = 0
    for part, n in STATE_LAYOUT:
        if part == name:
            return slice(start, start + n)
        start += n
    raise KeyError(f"{name!r} is not a state part; valid: {', '.join(p for p, _ in STATE_LAYOUT)}")

OBSERVATION = "observation"
"""The clean 37-dim state (the critic's input)."""
OBSERVATION_ACTOR = "observation_actor"
"""The noisy copy for the actor (asymmetric noise, Table III)."""

ACTION = "action"
REWARD = "reward"
REWARD_TERMS = "reward_terms"
"""The six unweighted terms r1..r6 of Table I: base velocity, base posture, feet velocity,
energy, body contact, feet contact."""

Q_REF = "q_ref"
"""The RAG's reference joint command a' (paper convention)."""
Q_CMD = "q_cmd"
"""The joint command q* the PD controllers received."""
TARGET_VEL = "target_vel"
BASE_POS = "base_pos"
FOOT_POS = "foot_pos"
"""World positions of the four feet (their URDF link frames), in ``LEGS`` order, flat (12,)."""
UNSTABLE = "sim_unstable"
"""True when the simulation blew up (NaN or huge velocities) and the episode was cut."""


DONE = "done"
TERMINATED = "terminated"
TRUNCATED = "truncated"
NEXT = "next"

TASK_ID = "task_id"
"""Index of the robot's task in ``FaultInjection``'s task list (-1 for a fixed fault)."""
FAULT_KIND = "fault_kind"
"""Per joint, the index of its fault kind in ``pipeline.world.faults.FAULT_KINDS`` (0: healthy)."""
FAULT_VECTOR = "fault_vector"
"""The true fault as an oracle reads it (``Fault.vector``): privileged, never the policy's or a
deployed robot's input; only the oracle's extrinsics network reads it."""
FAULT_VALUE = "fault_value"
"""Per joint, its fault kind's parameter (a stuck angle in rad, a weak motor's torque fraction)."""

# Policy and learner entries.
Z = "z"
"""The task latent the actor, Q and V read."""
Z_LOC = "z_loc"
Z_VAR = "z_var"
CONTEXT = "context"
"""One transition (s, a, r, s') as a flat vector, the context encoder's input."""
LOC = "loc"
SCALE = "scale"
"""The actor's pre-tanh Gaussian."""
LEG_LOGITS = "leg_logits"
STATE_ACTION_VALUE = "state_action_value"
STATE_VALUE = "state_value"
"""TorchRL's names for the Q and V outputs (its losses read them)."""

# The Decision Transformer's dataset and model entries.
RETURN_TO_GO = "return_to_go"
"""The sum of an episode's rewards from this step to its end."""
ACTION_PRED = "action_pred"
"""The DT's predicted action (its loss compares it with ``ACTION``)."""
EPISODE = "episode"
"""A dataset episode's index (the slice sampler keeps a context inside one episode)."""
EPISODE_STEP = "episode_step"

# A transition as the context encoder reads it: (s, a, r, s') on the actor's (noisy)
# observations, concatenated in this order.
CONTEXT_PARTS = (OBSERVATION_ACTOR, ACTION, (NEXT, REWARD), (NEXT, OBSERVATION_ACTOR))

# What a collection worker's policy reads to run Algorithm 1's round on its own
# (``transforms.RoundContext`` writes them; ``pipeline.learn.workers.RoundLatent`` reads them).
ROUND_STEP = "round_step"
"""The step's index within its collection round (0 .. 2 x steps_per_phase - 1)."""
LAST_TRANSITION = "last_transition"
"""The previous step's transition as a context vector (``CONTEXT_PARTS``); kept across resets."""
ROBOT = "robot"
"""The robot's index over all workers: the learner routes its transitions by it."""
CURRICULUM_LEVEL = "curriculum_level"
"""Table IV level the learner publishes to workers with the weights; ``FaultInjection`` reads it."""
