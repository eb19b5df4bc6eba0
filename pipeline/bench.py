"""Benchmarks (not timed tests).

    python -m pipeline.bench env [--robot a1] [--steps N] [--num-envs 1 4 8] [--engine mujoco] [--json FILE]
    python -m pipeline.bench update [--threads N] [--no-compile] [--settings-only] [--json FILE]
    python -m pipeline.bench critics [--steps N] [--rounds N] [--json FILE]
    python -m pipeline.bench loop [--robot a1|lite3] [--rounds N] [--no-ray] [--json FILE]
    python -m pipeline.bench inference [--checkpoint FILE] [--networks quick|paper] [--json FILE]

``env`` measures, in one run on the same robot and sim settings, (a) a bare loop
over ``QuadrupedSim`` driven by the numpy gait (no torch) and (b) the full TorchRL
env with FaultInjection, ObservationNoise and RAGResidual under ``env.rollout``,
and prints control steps/s for both and the ratio b/a (target: at least 0.85); with
``--engine mujoco`` on the MuJoCo engine, and the bare loop on MuJoCo against PyBullet.
The two are interleaved over several rounds and the best round of each is kept,
so a burst of load from other processes on this shared machine hurts neither.
``update``, ``critics``, ``loop`` and ``inference`` are described in
``pipeline.benchmarks.update``, ``pipeline.benchmarks.critics``, ``pipeline.benchmarks.loop`` and
``pipeline.benchmarks.inference``.
"""

from __future__ import annotations

import argparse
import json
import sys

import torch

from pipeline.benchmarks.env import bench_env
from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, add_robot_args, fail, robot_from_args
from pipeline.world.sim import ENGINES


def bench_update_cli(args) -> dict:
    from pipeline.benchmarks.limit import bench_settings
    from pipeline.benchmarks.limit import report as settings_report
    from pipeline.benchmarks.update import bench_update

    settings = bench_settings(steps=args.steps, rounds=args.rounds)
    print(settings_report(settings), flush=True)
    if args.settings_only:
        return {"quick_settings": settings}
    torch.set_num_threads(args.threads)
    result = bench_update(batch=args.batch_size, context=args.context_batch_size, steps=args.steps,
                          rounds=args.rounds, compile=args.compile)
    print(f"meta-SAC gradient step, {result['tasks']} tasks x batch {result['batch_size']} "
          f"(context {result['context_batch_size']}), Table II networks, {args.threads} torch threads: "
          f"project {result['project_ms']:.1f} ms, plain torch {result['plain_ms']:.1f} ms, "
          f"ratio {result['ratio']:.3f} (target <= 1.15)", flush=True)
    for name, label in (("project_fused_adam", "fused Adam"), ("project_compiled", "compiled + fused Adam"),
                        ("project_meta_redq", "Ref+MetaREDQ (10 critics)"),
                        ("project_meta_redq_vmap", "Ref+MetaREDQ, vmapped critics")):
        if f"{name}_ms" in result:
            flops = result.get(f"{name}_flops_vs_project")
            work = f"; {flops:.2f}x the FLOPs" if flops is not None else ""
            warm = result["warmup_s"][name]
            print(f"  {label}: {result[f'{name}_ms']:.1f} ms ({result[f'{name}_vs_project']:.2f}x of eager "
                  f"with torch's default Adam{work}; first 3 calls {warm:.1f} s)", flush=True)
    return {**result, "quick_settings": settings}


def bench_critics_cli(args) -> dict:
    from pipeline.benchmarks.critics import bench_critics, report

    result = bench_critics(steps=args.steps, rounds=args.rounds)
    print(report(result))
    return result


def bench_loop_cli(args) -> dict:
    from pipeline.benchmarks.loop import CASES, bench_loop, report

    cases = [c for c in CASES if c.collector != "ray"] if args.no_ray else CASES
    result = bench_loop(robot_from_args(args), rounds=args.rounds, cases=cases, urdf=args.urdf)
    print(report(result))
    return result


def bench_inference_cli(args) -> dict:
    from pipeline.benchmarks.inference import NETWORKS, bench_inference, report

    if args.networks not in NETWORKS:
        raise CliError(f"unknown networks {args.networks!r}; valid choices: {', '.join(NETWORKS)}")
    result = bench_inference(checkpoint=args.checkpoint, networks=args.networks, calls=args.steps,
                             rounds=args.rounds)
    print(report(result))
    return result


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.bench", description=__doc__)
    sub = parser.add_subparsers(dest="what", required=True)
    env = sub.add_parser("env", help="TorchRL env overhead against a bare PyBullet loop")
    add_robot_args(env)
    env.add_argument("--steps", type=int, default=500, help="control steps per round")
    env.add_argument("--rounds", type=int, default=3)
    env.add_argument("--num-envs", type=int, nargs="+", default=[1, 8],
                     help="robots per env (each value measured in the same run)")
    env.add_argument("--json", default=None, help="also write the figures to this file")
    env.add_argument("--engine", default="pybullet", choices=ENGINES,
                     help="the sim's engine; mujoco also times it against PyBullet in the same run")
    upd = sub.add_parser("update", help="one meta-SAC gradient step: project vs plain torch")
    upd.add_argument("--steps", type=int, default=10, help="gradient steps per round")
    upd.add_argument("--rounds", type=int, default=10,
                     help="interleaved rounds; each side keeps its best (the host is shared and noisy)")
    upd.add_argument("--batch-size", type=int, default=256)
    upd.add_argument("--context-batch-size", type=int, default=64)
    upd.add_argument("--threads", type=int, default=2, help="torch intra-op threads of the learner")
    upd.add_argument("--compile", action=argparse.BooleanOptionalAction, default=True,
                     help="also time the torch.compile'd objective (about 30 s of compilation)")
    upd.add_argument("--settings-only", action="store_true",
                     help="only the quick preset's step in each setting (precision, passes, threads) "
                          "against the GEMM peak; not the Table II project-vs-plain comparison")
    upd.add_argument("--json", default=None, help="also write the figures to this file")
    crit = sub.add_parser("critics", help="the quick preset's gradient step in each critic form")
    crit.add_argument("--steps", type=int, default=10, help="gradient steps per round")
    crit.add_argument("--rounds", type=int, default=5)
    crit.add_argument("--json", default=None, help="also write the figures to this file")
    loop = sub.add_parser("loop", help="the quick preset's training loop with each collector")
    add_robot_args(loop)
    loop.add_argument("--rounds", type=int, default=30, help="collection rounds per collector")
    loop.add_argument("--no-ray", action="store_true", help="leave the ray case out")
    loop.add_argument("--json", default=None, help="also write the figures to this file")
    inf = sub.add_parser("inference", help="latency of one control step: onnxruntime vs eager torch")
    inf.add_argument("--checkpoint", default=None, help="a meta-SAC checkpoint (default: untrained networks)")
    inf.add_argument("--networks", default="quick", help="without --checkpoint: quick or paper sizes")
    inf.add_argument("--steps", type=int, default=500, help="timed calls per case and round")
    inf.add_argument("--rounds", type=int, default=5)
    inf.add_argument("--json", default=None, help="also write the figures to this file")
    args = parser.parse_args(argv)
    try:
        if getattr(args, "steps", 1) <= 0 or args.rounds <= 0:
            raise CliError("--steps and --rounds must be positive integers")
        if args.what == "env":
            if min(args.num_envs) <= 0:
                raise CliError("--num-envs must be positive integers")
            result = bench_env(args, robot_from_args(args))
        elif args.what == "update":
            result = bench_update_cli(args)
        elif args.what == "critics":
            result = bench_critics_cli(args)
        elif args.what == "loop":
            result = bench_loop_cli(args)
        else:
            result = bench_inference_cli(args)
    except BAD_INPUT as err:
        return fail(err)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
