"""``symne verify``: prove which NE* variants give a skew-consistent Coriolis factorization."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ..verify.engines import ENGINES, FORMULATIONS, POLYNOMIAL_LIBRARIES
from ._common import UserError, choice_option, load_cli_robot, robot_options, robot_options_given


def _check_certificate(path: str, as_json: bool) -> int:
    from ..verify.certificates import check_certificate

    result = check_certificate(path)
    if as_json:
        import json

        click.echo(
            json.dumps(
                {
                    "certificate": path,
                    "holds": result.holds,
                    "variant": result.variant,
                    "entry": list(result.entry),
                    "stated": str(result.stated),
                    "exact": str(result.exact),
                    "float": result.floating,
                    "float_residual_0001": result.float_residual_0001,
                },
                indent=2,
            )
        )
    else:
        click.echo("\n".join(result.lines))
    return 0 if result.holds else 1


@click.command()
@click.option(
    "--dof", type=int, metavar="N", help="Joints of the general chain (all revolute unless --joints)."
)
@click.option(
    "--joints",
    metavar="LETTERS",
    help="Joint types of the general chain: R (revolute), P (prismatic), H (helical), e.g. RRPR.",
)
@click.option("--robot", metavar="NAME|FILE", help="A concrete robot instead: built-in name or robot file.")
@choice_option(
    "--engine",
    choices=ENGINES,
    default="auto",
    help="Exact polynomial identities (symbolic), or random points of prime fields (exact; fast for "
    "large N). auto: symbolic for a general chain; for --robot the general theorem for its joint types "
    "plus exact evaluation on its own numbers (seconds; symbolic on a robot can take GB).",
)
@choice_option(
    "--formulation",
    choices=FORMULATIONS,
    default="world",
    help="Trig-free world-frame variables, or the paper's symbolic DH rows (small N).",
)
@choice_option(
    "--polynomials",
    "--backend",
    "polynomials",
    choices=POLYNOMIAL_LIBRARIES,
    default="flint",
    help="Polynomial library of the symbolic engine (--backend: its old name, still accepted).",
)
@click.option("--planar", is_flag=True, help="The degenerate planar chain (all turning axes parallel).")
@click.option("--variants", metavar="LIST", help="Only these variants, e.g. 0001,1110,christoffel.")
@click.option("--trials", type=int, default=2, show_default=True, help="Random points (exact engine).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random points.")
@click.option("--jobs", type=int, default=1, show_default=True, help="Worker processes.")
@click.option("--quick", is_flag=True, help="Stop forming C* for a variant once it has failed.")
@click.option(
    "--no-split", is_flag=True, help="One polynomial problem, not one per link (slow; a cross-check)."
)
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON (schema: docs/verify.md).")
@click.option(
    "--certificates",
    "certificates_dir",
    metavar="DIR",
    help="Write a checkable certificate for each failing variant into DIR.",
)
@click.option("--check-certificate", metavar="FILE", help="Re-check a certificate exactly and in floats.")
@click.option("--no-progress", is_flag=True, help="No progress bar on stderr.")
@robot_options
def verify(
    dof,
    joints,
    robot,
    engine,
    formulation,
    polynomials,
    planar,
    variants,
    trials,
    seed,
    jobs,
    quick,
    no_split,
    as_json,
    certificates_dir,
    check_certificate,
    no_progress,
    **robot_choice,
):
    """Prove which NE* variants (the paper's 16, and christoffel) give Mdot = C* + C*^T.

    For a general serial chain (every geometric and inertial parameter free),
    or for a concrete robot (--robot).  Prints a table and a summary; exit
    code 0 when the run completes, whatever it finds.

    \b
    Examples:
      symne verify --dof 7
      symne verify --joints RRPR --json
      symne verify --engine exact --dof 200
      symne verify --robot lwr3 --certificates certs/
      symne verify --check-certificate certs/certificate-0100.json
    """
    if check_certificate:
        chain_options = (dof, joints, robot, planar, certificates_dir, variants)
        if any(x not in (None, False) for x in chain_options):
            raise UserError("--check-certificate: takes no other chain options (only --json)")
        return _check_certificate(check_certificate, as_json)
    if robot is None and dof is None and joints is None:
        raise UserError("give --dof N, --joints LETTERS or --robot NAME (see symne verify -h)")
    certificates = None
    if certificates_dir is not None:
        certificates = Path(certificates_dir)
        if certificates.exists() and not certificates.is_dir():
            raise UserError(f"--certificates {certificates}: exists and is not a folder")
    # Everything else (joint letters, dof against joints, robot against the
    # chain options, jobs, trials, variants) is checked by verify_variants,
    # whose one-line errors the CLI prints as they are.
    if robot is None and robot_options_given(robot_choice):
        raise UserError("--base, --tip, --gravity and --lock: apply with --robot")
    model = load_cli_robot(robot, **robot_choice) if robot is not None else None

    from ..verify import verify_variants

    bar = _Progress(enabled=not no_progress)
    try:
        report = verify_variants(
            dof,
            joints,
            robot=model,
            engine=engine,
            formulation=formulation,
            polynomials=polynomials,
            planar=planar,
            variants=[v.strip() for v in variants.split(",")] if variants is not None else None,
            trials=trials,
            seed=seed,
            jobs=jobs,
            exhaustive=not quick,
            split=not no_split,
            progress=bar,
        )
    finally:
        bar.close()
    if certificates is not None:
        _write_certificates(report, certificates, model, planar, seed)
    if as_json:
        click.echo(report.to_json(), nl=False)
    else:
        click.echo(report.table())
        click.echo(report.summary())
        for c in report.certificates:
            click.echo(f"certificate for {c['variant']}: {c['path'] or c['note']}")
    return 0


def _write_certificates(report, folder: Path, robot, planar: bool, seed: int):
    from ..verify.certificates import make_certificate, write_certificate

    inexact = report.robot is not None and not report.robot["exact"]
    for r in report.variants:
        if r.skew_consistent:
            continue
        if inexact:  # a certificate needs the robot's own numbers, exactly
            note = "the robot's parameters are not exactly rational: no certificate"
            report.certificates.append({"variant": r.variant, "path": None, "note": note})
            continue
        cert = make_certificate(r.variant, report.joints, planar=planar, seed=seed, robot=robot)
        if cert is None:
            report.certificates.append({"variant": r.variant, "path": None, "note": "no violation found"})
            continue
        path = write_certificate(cert, folder / f"certificate-{r.variant}.json")
        report.certificates.append({"variant": r.variant, "path": str(path)})


class _Progress:
    """A click progress bar on stderr, shown only for runs that take a while."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()
        self._bar = None

    def __call__(self, total, step=None):
        if not self.enabled:
            return
        if total is not None:
            self._bar = click.progressbar(length=total, label="verifying", file=sys.stderr, show_eta=True)
            self._bar.__enter__()
        elif self._bar is not None:
            self._bar.update(step)

    def close(self):
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
            self._bar = None
