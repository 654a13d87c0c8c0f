"""``place-by-touch faults``: the fault campaign, every episode judged by physics."""

from __future__ import annotations

import argparse
from pathlib import Path

from apps.cli.common import (
    UserError,
    add_batch_args,
    add_skill_args,
    emit,
    load_profiles,
    make_backend,
    out_dir,
    positive_int,
    quiet_logging,
    seed,
    skill_config,
    skill_flags,
)


def add_parser(sub) -> None:
    f = sub.add_parser("faults", help="inject random faults at random phases and judge every episode by physics",
                       description="Fault campaign: noise, spikes, NaN, frozen frames, dropouts, slips, grip loss, IK "
                                   "failures, estimator exceptions, preemption; unsafe outcomes counted.")
    f.add_argument("--episodes", type=positive_int, default=300)
    f.add_argument("--seed", type=seed, default=0)
    f.add_argument("--estimator", default="tactile")
    add_skill_args(f, "verify (and correct) the tilt at contact; a fifth of the faults then fall in that phase")
    add_batch_args(f, Path("out/faults"))
    f.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    import estimators

    quiet_logging()
    _, sensor = load_profiles(a)
    if not estimators.is_available(a.estimator):
        raise UserError(f"argument --estimator: unknown estimator {a.estimator!r}; available: {', '.join(estimators.available())}")
    out = out_dir(a.out)
    from sim_harness.campaign import CampaignSetup, run_campaign

    command = (f"place-by-touch faults --episodes {a.episodes} --seed {a.seed} --estimator {a.estimator} --robot {a.robot}"
               + "".join(f" {flag}" for flag in skill_flags(a)) + f" --out {a.out}")
    config = skill_config(a)
    res = run_campaign(a.episodes, a.seed, make_backend(a), out, CampaignSetup(a.robot, sensor, a.estimator, config),
                       not a.no_progress, command)
    emit(res, a.json, f"{res['episodes']} episodes: {res['unsafe']} unsafe, {res['crashes']} crashed, "
                      f"{res['uncoded_failures']} uncoded failures; wrote {out}/report.md, episodes.csv")
    return 0
