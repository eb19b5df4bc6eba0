"""The deploy loop: exported ONNX graphs driving the PyBullet robot as on hardware (section IV-F),
with no torch on the path: the RAG, the actor's residual on the noisy state and z, the
Butterworth filter, the ramp to the motor rate, and Algorithm 2 (or the online selection
module) on the robot. ``OnnxPolicy`` checks
a directory against its ``deploy.json``; ``run_deploy`` returns ``rollout.npz``'s arrays and
``metrics.json``'s entries, as ``pipeline.evaluation.episodes`` does."""

from __future__ import annotations

import dataclasses
import json
import os
import time

import numpy as np

from pipeline.deployment.realtime import RealtimeClock
from pipeline.world import keys
from pipeline.world.command import ACTION_MEANINGS
from pipeline.world.command_filter import ButterworthFilter, FilterConfig
from pipeline.world.env_config import EnvConfig, make_gait, onset_rng
from pipeline.world.episode import STEP_ARRAYS, episode_record
from pipeline.world.errors import BadInput
from pipeline.world.faults import Fault, reference_leg_avoiding
from pipeline.world.noise import std_vector
from pipeline.world.online_selection import OnlineSelection, OnlineSelectionConfig
from pipeline.world.robots import LEGS
from pipeline.world.sim import make_sim

FORMAT = "motorstuck/deploy/1"
"""``deploy.json``'s format tag; ``pipeline.export`` writes it (export imports torch, this file not)."""
CONTROL_HZ = 50.0


def session(path: str):
    """One intra-op thread: a 50 Hz loop of small graphs gains nothing from a thread pool."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    return ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])


class OnnxPolicy:
    """The three exported graphs of a directory, checked against its ``deploy.json``."""

    def __init__(self, directory: str):
        path = os.path.join(directory, "deploy.json")
        if not os.path.isdir(directory):
            raise BadInput(f"--onnx {directory} is not a directory; valid: the output of pipeline.export")
        if not os.path.isfile(path):
            raise BadInput(f"{directory} has no deploy.json; valid: a directory written by pipeline.export")
        try:
            with open(path) as f:
                self.config = json.load(f)
        except (OSError, ValueError) as err:
            raise BadInput(f"{path} is not valid JSON ({err})") from None
        if not isinstance(self.config, dict) or self.config.get("format") != FORMAT:
            raise BadInput(f"{path} is not a {FORMAT} file; valid: a directory written by pipeline.export")
        self.sessions = {}
        for name, spec in self.config["graphs"].items():
            file = os.path.join(directory, spec["file"])
            try:
                sess = session(file)
            except Exception as err:  # onnxruntime raises its own classes for every kind of bad file
                raise BadInput(f"{file} is not a loadable ONNX graph ({type(err).__name__})") from None
            inputs = [i.name for i in sess.get_inputs()]
            outputs = [o.name for o in sess.get_outputs()]
            if inputs != spec["inputs"] or outputs != spec["outputs"]:
                raise BadInput(f"{file} has inputs {inputs} and outputs {outputs}; deploy.json says "
                               f"{spec['inputs']} and {spec['outputs']}")
            self.sessions[name] = sess
        self.latent_dim = int(self.config["latent_dim"])
        action = self.config.get("action", {})
        if action.get("residual") not in ACTION_MEANINGS or "selection_module" not in self.config:
            raise BadInput(f"{path} does not say what the action means or whether the policy has a "
                           f"selection module (an export from before both were recorded); valid: a "
                           f"directory re-exported with pipeline.export (residual one of "
                           f"{', '.join(ACTION_MEANINGS)})")
        self.meaning = ACTION_MEANINGS[action["residual"]]
        self.bound = float(action["bound"])
        self.selection_module = bool(self.config["selection_module"])
        self._check_shapes()

    def _check_shapes(self) -> None:
        """A mismatched directory (graphs from different runs) fails here, not mid-episode."""
        obs = sum(n for _, n in self.config["observation_layout"])
        trans = sum(n for _, n in self.config["context_layout"])
        expect = {("actor", "observation"): obs, ("actor", "z"): self.latent_dim,
                  ("recognizer", "z"): self.latent_dim, ("encoder", "context"): trans}
        for (graph, name), size in expect.items():
            shape = {i.name: i.shape for i in self.sessions[graph].get_inputs()}[name]
            if shape[-1] != size:
                raise BadInput(f"{graph}.onnx input {name!r} has size {shape[-1]}; deploy.json implies "
                               f"{size} (graphs and deploy.json from different exports?)")

    def act(self, observation: np.ndarray, z: np.ndarray) -> np.ndarray:
        feed = {"observation": observation[None].astype(np.float32), "z": z[None].astype(np.float32)}
        return self.sessions["actor"].run(None, feed)[0][0]

    def posterior(self, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        loc, var = self.sessions["encoder"].run(None, {"context": context.astype(np.float32)})
        return loc, var

    def leg_probs(self, z: np.ndarray) -> np.ndarray:
        return self.sessions["recognizer"].run(None, {"z": z[None].astype(np.float32)})[0][0]


def check_selection(policy: OnnxPolicy, online) -> None:
    """``BadInput`` when the online selection module is asked of a policy without a selection module."""
    if online is not None and not policy.selection_module:
        raise BadInput(f"this policy ({policy.config.get('method')}) has no selection module (deploy.json: "
                       "selection_module false); valid: --selection once, which keeps z = 0 and the "
                       "reference leg FL for it")


def state_vector(state: dict) -> np.ndarray:
    return np.concatenate([np.asarray(state[k], dtype=np.float32).reshape(-1) for k, _ in keys.STATE_LAYOUT])


def run_deploy(policy: OnnxPolicy, robot, fault: Fault, env_config: EnvConfig, *, seed: int = 0,
               filter_config: FilterConfig = FilterConfig(), interpolation: bool = True,
               noise: bool = True, adapt: bool = True, true_leg: str | None = None,
               online: OnlineSelectionConfig | None = None,
               clock: RealtimeClock | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """One episode of the deploy loop; returns ``rollout.npz`` arrays and ``metrics.json``.

    ``online``: the online selection module (``pipeline.world.online_selection``) instead of
    Algorithm 2's one reading; ``env_config.onset_seconds`` lets the fault strike mid-episode.
    ``clock``: run each step at its 50 Hz release on the wall clock (``metrics["realtime"]``);
    without it the loop runs as fast as it can. The action means what ``deploy.json`` says
    (``ACTION_MEANINGS``); a policy without a selection module keeps z = 0 and its first
    reference leg (no Algorithm 2, no online module), as in its evaluation."""
    check_selection(policy, online)
    adapt = adapt and policy.selection_module
    # The ramp to the motor rate is the sim's own (``command_ramp``), so a policy trained
    # with it sees the same command path here.
    sim = make_sim(robot, dataclasses.replace(env_config.sim, command_ramp=interpolation), seed=seed)
    gait = make_gait(robot, env_config, ref_leg=policy.config.get("initial_reference_leg", "FL"))
    rng = np.random.default_rng(seed)
    std = std_vector().astype(np.float32) if noise else np.zeros(keys.STATE_DIM, dtype=np.float32)
    adapt_steps = int(policy.config["adapt_steps"])
    filt = ButterworthFilter(12, filter_config, rate_hz=CONTROL_HZ) if filter_config.enabled else None

    def sense(state):
        return state_vector(state) + rng.standard_normal(keys.STATE_DIM).astype(np.float32) * std

    onset = env_config.episode_onset(onset_rng(seed))
    state = sim.reset(fault, target_vel=env_config.target_vel, onset=onset,
                      onset_lock=env_config.onset_lock)
    gait.reset()
    selection = OnlineSelection(online, reference_leg=gait.ref_leg) if adapt and online else None
    start = np.asarray(state[keys.BASE_POS]).copy()
    obs, z = sense(state), np.zeros(policy.latent_dim, dtype=np.float32)
    context, adaptation = [], None
    rows = {name: [] for name in (*STEP_ARRAYS, "q_ref", "reward", "done", "terminated", "sim_unstable")}
    for step in range(env_config.max_steps):
        if clock is not None:
            clock.wait(step)
        action = policy.act(obs, z)
        command, q_ref = policy.meaning.compose(filt(action) if filt else action, gait=gait, robot=robot,
                                                bound=policy.bound)
        command, q_ref = command.astype(np.float32), q_ref.astype(np.float32)
        physics = time.perf_counter()
        state = sim.step(command)
        if clock is not None:
            clock.physics(time.perf_counter() - physics)
        gait.update(state[keys.FOOT_CONTACT])
        next_obs = sense(state)
        fell, truncated = bool(state["fell"]), step + 1 >= env_config.max_steps
        for name, key in STEP_ARRAYS.items():
            rows[name].append(np.asarray(state[key], dtype=np.float32))
        rows["q_ref"].append(q_ref)
        rows["reward"].append(np.float32(state[keys.REWARD]))
        rows["done"].append(fell or truncated)
        rows["terminated"].append(fell)
        rows["sim_unstable"].append(bool(state[keys.UNSTABLE]))
        transition = np.concatenate([obs, action, [state[keys.REWARD]], next_obs])
        if selection is not None:
            if selection.push(transition):  # a reading is due: z at once, the leg by hysteresis
                z = policy.posterior(selection.context())[0].astype(np.float32)
                leg = selection.read(step + 1, policy.leg_probs(z))
                if leg != gait.ref_leg:
                    gait.set_reference_leg(leg)
        elif adapt and adaptation is None:
            context.append(transition)
            if len(context) == adapt_steps:  # Algorithm 2: infer z, find the leg, switch
                loc, _ = policy.posterior(np.stack(context))
                z = loc.astype(np.float32)
                probs = policy.leg_probs(z)
                predicted = LEGS[int(np.argmax(probs))]
                gait.set_reference_leg(reference_leg_avoiding([predicted]))
                adaptation = {"adapt_steps": adapt_steps, "predicted_leg": predicted, "true_leg": true_leg,
                              "reference_leg": gait.ref_leg,
                              "leg_probabilities": {leg: float(p) for leg, p in zip(LEGS, probs)}}
        obs = next_obs
        if clock is not None:
            clock.done(step)
        if fell:
            break
    struck, onset_step = sim.fault, sim.onset_step  # onset_step None: no onset (or not reached)
    sim.close()
    data, metrics = episode_record({k: np.stack(v) for k, v in rows.items()}, start,
                                   struck if onset_step is not None else fault, env_config, onset_step)
    metrics["reference_leg"] = gait.ref_leg
    if selection is not None:
        adaptation = {**selection.summary(), "true_leg": true_leg}
    if adaptation is not None:
        metrics["adaptation"] = adaptation
    if clock is not None:
        metrics["realtime"] = clock.summary()
    return data, metrics
