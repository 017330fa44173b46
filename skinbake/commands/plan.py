"""``skinbake plan CHARACTER``: what a bake would run, and why. Runs nothing."""

from __future__ import annotations

import argparse
import json

from skinbake.commands import path_arg

NAME = "plan"
HELP = "print the passes a bake would run and the reason for each (runs nothing)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("character", type=path_arg, help="character folder (holds skinbake.toml)")
    p.add_argument("--json", action="store_true", help="machine-readable output")


def run(args: argparse.Namespace) -> int:
    from skinbake.passes import default_registry
    from skinbake.pipeline.config import load_config
    from skinbake.pipeline.planner import make_plan

    registry = default_registry()
    config = load_config(args.character, registry)
    plan = make_plan(config, registry)
    if args.json:
        print(json.dumps({"character": config.name, **plan.as_json()}, indent=2))
        return 0
    print(f"character {config.name} ({config.file})")
    print("effects:")
    for e, why in plan.effects.items():
        print(f"  {e}: {why}")
    print("passes, in order:")
    for i, pp in enumerate(plan.passes, 1):
        outs = ", ".join(o.name for o in pp.bake_pass.outputs_for(config))
        print(f"  {i}. {pp.name}: {pp.reason}  -> {outs}")
    for e, why in plan.skipped:
        print(f"  not baked: {e}: {why}")
    return 0
