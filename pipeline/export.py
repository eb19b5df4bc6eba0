"""Export a meta-SAC checkpoint for deployment: three ONNX graphs and ``deploy.json``.

    python -m pipeline.export --checkpoint runs/<run>/checkpoints/last.pt --out DIR

* ``encoder.onnx``: ``context`` (N, transition) -> ``z_loc``, ``z_var`` (latent,), the
  product-of-Gaussians posterior over a context of any length N >= 1;
* ``recognizer.onnx``: ``z`` (B, latent) -> ``leg_probs`` (B, 4), softmax over FL, FR, HL, HR;
* ``actor.onnx``: ``observation`` (B, 37), ``z`` (B, latent) -> ``action`` (B, 12), the
  deterministic residual ``bound * tanh(loc)`` in rad.

``deploy.json`` says what a controller needs besides the graphs (robot, joint order and
convention, residual bound, PD gains, rates, filter, observation and context layouts)
and the parity measured at export. Files are written under temporary names and
renamed, ``deploy.json`` last, so a directory with ``deploy.json`` is complete.
"""

from __future__ import annotations

import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, fail
from pipeline.deployment.export import OPSET, export


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.export", description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True,
                        help="a checkpoint of the meta-SAC family, every model-free recipe "
                             "(runs/<run>/checkpoints/last.pt); DT and model-based ones are refused")
    parser.add_argument("--out", required=True, help="output directory for the graphs and deploy.json")
    parser.add_argument("--urdf", default=None, help="the robot's URDF, for robots that do not ship one")
    args = parser.parse_args(argv)
    try:
        config = export(args.checkpoint, args.out, urdf=args.urdf)
    except BAD_INPUT as err:
        return fail(err)
    diff = ", ".join(f"{k} {v:.1e}" for k, v in config["parity_max_abs_diff"].items())
    print(f"exported {config['robot']} policy (opset {OPSET}) to {args.out}: encoder, recognizer, actor; "
          f"max |onnxruntime - torch| {diff}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
