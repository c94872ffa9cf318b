"""jaxdem against YADE on the peer's bonded compression (issue 19 goal 1), with jaxdem
stepping by PFC's critical-step rule and by the spectral one, each against the one YADE run,
side by side in one process pinned to one core (:func:`jaxdem.bench.peers.run_peer_comparison`)::

    python sweeps/peer_time_steps.py --core 1 --json results/peer_time_steps.json

``--quick`` uses the 20 × 40 mm cylinder instead of the 38 × 76 mm one; ``--float32`` adds
float32 runs; ``--rules``, ``--spectral-safety`` and ``--own-safety`` pick jaxdem's time-step
rules and factors (``--rules own --own-safety 0.2``: a converged reference of the twin).
"""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default="results/peer_time_steps.json")
    ap.add_argument("--core", type=int, default=None)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--float32", action="store_true")
    ap.add_argument("--rules", default="own,spectral", help="jaxdem's time-step rules")
    ap.add_argument("--spectral-safety", type=float, default=None,
                    help="the spectral rule's safety factor (default 0.5)")
    ap.add_argument("--own-safety", type=float, default=None,
                    help="PFC's rule's safety factor for jaxdem (default 0.8, YADE's)")
    args = ap.parse_args(argv)
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxdem.bench.peers import run_peer_comparison
    from jaxdem.labtests.loading import SPECTRAL_SAFETY

    dtypes = (jnp.float64, jnp.float32) if args.float32 else (jnp.float64,)
    run_peer_comparison(quick=args.quick, core=args.core, dtypes=dtypes,
                        dt_rules=tuple(args.rules.split(",")),
                        spectral_safety=args.spectral_safety or SPECTRAL_SAFETY,
                        own_safety=args.own_safety,
                        pack_stress_tol=None if args.quick else 1e-3, json_path=args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
