"""Simulate a flight-test campaign with known truth: the ATTAS-like aircraft flown through the
paper's program (dynamic maneuvers, steady sideslips, accelerations, wind boxes, tower
flybys) and recorded by the flight-test instrumentation, every effect switchable.

Writes ``DIR/campaign`` (campaign.toml, one CSV per maneuver, flyby_log.csv),
``DIR/flyby`` (site.toml, photos.csv) and ``DIR/truth.json``.

Examples::

    flowangles simulate --out sim
    flowangles simulate --out sim --small --seed 7 --no-noise
    flowangles simulate --out sim --delay-alpha 0.2 --effect probe_position_error=0.3,0,0
    flowangles simulate --out sim --turbulence light --effect bias_gyro=0.001,0,0
"""

from __future__ import annotations

import argparse
import time
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

NAME = "simulate"
HELP = "simulate a synthetic flight-test campaign with known truth"

_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output folder (campaign/, flyby/, truth.json)")
    p.add_argument("--seed", type=int, default=2003, help="random seed (default 2003)")
    p.add_argument("--small", action="store_true",
                   help="a tiny quick campaign (2 dynamic, 1 sideslip, 1 accel, 1 short wind "
                        "box, 6 flybys)")
    p.add_argument("--maneuvers", type=int, default=None, metavar="N",
                   help="number of dynamic maneuvers (default 32, with --small 2)")
    p.add_argument("--no-noise", action="store_true", help="switch all sensor noise off")
    p.add_argument("--no-quantization", action="store_true", help="switch quantization off")
    p.add_argument("--ideal", action="store_true",
                   help="perfect sensors: no noise, bias, delay, position error (then --effect "
                        "switches single effects on)")
    p.add_argument("--turbulence", default="none", metavar="LEVEL",
                   help="Dryden turbulence: none, light, moderate, severe or sigma_w in m/s")
    p.add_argument("--delay-alpha", type=float, metavar="S", help="time delay of pda [s]")
    p.add_argument("--delay-beta", type=float, metavar="S", help="time delay of pdb [s]")
    p.add_argument("--delay-q", type=float, metavar="S",
                   help="time delay of the dynamic pressure in pda, pdb [s]")
    p.add_argument("--k-alpha", type=float, metavar="K",
                   help="constant K_alpha [1/deg] instead of the Mach law")
    p.add_argument("--k-beta", type=float, metavar="K", help="constant K_beta [1/deg]")
    p.add_argument("--vanes", choices=("none", "add", "replace"), default=None,
                   help="flow-angle vanes: add alpha, beta channels, or replace pda, pdb")
    p.add_argument("--wind", type=_pair, default=None, metavar="SPEED,FROM",
                   help="constant wind of the dynamic, sideslip and accel maneuvers "
                        "[m/s, deg] (default still air)")
    p.add_argument("--gps-all", action="store_true", help="record GPS in every maneuver")
    p.add_argument("--effect", action="append", default=[], metavar="NAME=VALUE",
                   help="set any sensor effect (see flowangles.simulation.sensors."
                        "SensorEffects), e.g. "
                        "bias_pda=150 or imu_position_error=0.1,0,0; repeatable")
    p.add_argument("--no-photos", action="store_true",
                   help="do not render the tower photographs (flight data only)")
    p.add_argument("--photo-scale", type=float, default=0.5, metavar="S",
                   help="size of the rendered photographs relative to the cameras' "
                        "5472x3648 (default 0.5; site.toml is written to match)")
    p.add_argument("--quiet", action="store_true", help="print only the summary line")


def _pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SPEED,FROM (two numbers), got {text!r}"
                                         ) from None
    return a, b


def parse_effect(text: str, effects) -> Any:
    """Apply one ``NAME=VALUE`` to `effects` (a SensorEffects); ValueError naming the problem."""
    from flyby.io.tomlfile import did_you_mean
    if "=" not in text:
        raise ValueError(f"--effect must be NAME=VALUE, got {text!r}")
    name, value = (s.strip() for s in text.split("=", 1))
    known = {f.name: f for f in fields(effects)}
    if name not in known:
        raise ValueError(f"--effect: unknown effect {name!r}{did_you_mean(name, known)}")
    default = getattr(effects, name)
    try:
        if isinstance(default, bool):
            low = value.lower()
            if low not in _TRUE | _FALSE:
                raise ValueError
            parsed: Any = low in _TRUE
        elif isinstance(default, tuple):
            parsed = tuple(float(v) for v in value.split(","))
        elif isinstance(default, str):
            parsed = value
        else:
            parsed = float(value)
    except ValueError:
        kind = ("true/false" if isinstance(default, bool) else
                "comma-separated numbers" if isinstance(default, tuple) else "a number")
        raise ValueError(f"--effect {name}: expected {kind}, got {value!r}") from None
    return replace(effects, **{name: parsed})


def build_config(args: argparse.Namespace):
    """The SimulationConfig of the command-line options."""
    from flowangles.simulation.sensors import SensorEffects
    from flowangles.simulation.simulator import SimulationConfig
    eff = SensorEffects.ideal() if args.ideal else SensorEffects()
    if args.no_noise:
        eff = replace(eff, noise=False)
    if args.no_quantization:
        eff = replace(eff, quantization=False)
    for opt, field in (("delay_alpha", "tau_alpha"), ("delay_beta", "tau_beta"),
                       ("delay_q", "tau_q")):
        value = getattr(args, opt)
        if value is not None:
            if not 0.0 <= value <= 2.0:
                raise ValueError(f"--{opt.replace('_', '-')} must be within 0-2 s, got {value}")
            eff = replace(eff, **{field: value})
    for opt in ("k_alpha", "k_beta"):
        value = getattr(args, opt)
        if value is not None:
            if not 0.001 <= value <= 1.0:
                raise ValueError(f"--{opt.replace('_', '-')} must be within 0.001-1 per deg, "
                                 f"got {value}")
            eff = replace(eff, **{f"{opt}_per_deg": (value,), f"{opt}_mach": (0.0,)})
    if args.vanes is not None:
        eff = replace(eff, vanes=args.vanes)
    for text in args.effect:
        eff = parse_effect(text, eff)
    if args.maneuvers is not None and not 0 <= args.maneuvers <= 200:
        raise ValueError(f"--maneuvers must be within 0-200, got {args.maneuvers}")
    extra = {} if args.wind is None else {"maneuver_wind": args.wind}
    if args.wind is not None and not 0.0 <= args.wind[0] <= 40.0:
        raise ValueError(f"--wind speed must be within 0-40 m/s, got {args.wind[0]}")
    return SimulationConfig(seed=args.seed, effects=eff, turbulence=args.turbulence,
                            small=args.small, gps_all=args.gps_all,
                            n_dynamic=args.maneuvers,
                            **extra)


def run(args: argparse.Namespace) -> int:
    from flowangles import __version__
    from flowangles.simulation.io import condition_summary, write_simulation
    from flowangles.simulation.simulator import build_campaign
    from flyby.io.result_set import ResultSet, check_output_folder

    argv = ["flowangles", NAME] + [f"--{k.replace('_', '-')}={v}" for k, v in
                                   sorted(vars(args).items())
                                   if not k.startswith("_") and k != "command"]
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    config = build_config(args)
    if not 0 < args.photo_scale <= 1:
        raise ValueError(f"--photo-scale must be in (0, 1], got {args.photo_scale}")
    check_output_folder(args.out)        # before the simulation, not after it
    t0 = time.perf_counter()
    campaign = build_campaign(config)
    t1 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if not args.quiet and (done == total or done % 8 == 0):
            print(f"  rendered {done}/{total} photographs", flush=True)

    with ResultSet(args.out, NAME, software=f"flowangles {__version__}",
                   argv=argv) as rs:
        paths = rs.finals(write_simulation(rs.staging, campaign, photos=not args.no_photos,
                                           photo_scale=args.photo_scale, progress=progress))
    t2 = time.perf_counter()
    if not args.quiet:
        for line in condition_summary(campaign):
            print(line)
    kinds = [m.spec.kind for m in campaign.maneuvers]
    counts = ", ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds))
    photos = ("no photographs" if args.no_photos or not campaign.photos
              else f"{len(campaign.photos)} photographs")
    print(f"simulated {counts} maneuvers and {photos} in "
          f"{t1 - t0:.1f} s, written in {t2 - t1:.1f} s: {paths['campaign_toml']}, "
          f"{paths['truth']}")
    return 0
