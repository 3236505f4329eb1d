"""``symne verify``: prove which NE* variants give a skew-consistent Coriolis factorization."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ._common import UserError


def _parse_dof(text):
    if text is None:
        return None
    try:
        dof = int(text)
    except ValueError:
        raise UserError(f"--dof {text}: expected a whole number of joints, such as 7") from None
    if dof < 1:
        raise UserError(f"--dof {text}: expected at least 1 joint")
    return dof


def _parse_variants(text):
    if text is None:
        return None
    from ..variants import Variant

    out = []
    for item in text.split(","):
        try:
            out.append(str(Variant(item.strip())))
        except ValueError:
            raise UserError(
                f"--variants: expected four bits such as 0001, or christoffel, got {item.strip()!r}"
            ) from None
    return out


def _load(robot: str):
    from ..loaders import load_robot

    try:
        return load_robot(robot)
    except (ValueError, OSError) as exc:
        raise UserError(str(exc).splitlines()[0] if str(exc) else f"--robot {robot}: cannot load") from None


def _check_certificate(path: str, as_json: bool) -> int:
    from ..verify.certificates import CertificateError, check_certificate

    try:
        result = check_certificate(path)
    except CertificateError as exc:
        raise UserError(str(exc)) from None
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
    "--dof", "dof_text", metavar="N", help="Joints of the general chain (all revolute unless --joints)."
)
@click.option("--joints", metavar="LETTERS", help="Joint types of the general chain, e.g. RRPR.")
@click.option("--robot", metavar="NAME|FILE", help="A concrete robot instead: built-in name or robot file.")
@click.option(
    "--engine",
    type=click.Choice(["symbolic", "exact"]),
    default="symbolic",
    show_default=True,
    help="Exact polynomial identities, or random points of prime fields (fast for large N).",
)
@click.option(
    "--formulation",
    type=click.Choice(["world", "dh"]),
    default="world",
    show_default=True,
    help="Trig-free world-frame variables, or the paper's symbolic DH rows (small N).",
)
@click.option(
    "--backend",
    type=click.Choice(["flint", "sympy"]),
    default="flint",
    show_default=True,
    help="Polynomial arithmetic of the symbolic engine.",
)
@click.option("--planar", is_flag=True, help="The degenerate planar chain (all revolute axes parallel).")
@click.option(
    "--variants", "variants_text", metavar="LIST", help="Only these variants, e.g. 0001,1110,christoffel."
)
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
def verify(
    dof_text,
    joints,
    robot,
    engine,
    formulation,
    backend,
    planar,
    variants_text,
    trials,
    seed,
    jobs,
    quick,
    no_split,
    as_json,
    certificates_dir,
    check_certificate,
    no_progress,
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
        chain_options = (dof_text, joints, robot, planar, certificates_dir, variants_text)
        if any(x not in (None, False) for x in chain_options):
            raise UserError("--check-certificate: takes no other chain options (only --json)")
        return _check_certificate(check_certificate, as_json)
    dof = _parse_dof(dof_text)
    if robot is not None and (dof is not None or joints is not None):
        raise UserError("--robot: give either --robot or --dof/--joints, not both")
    if robot is None and dof is None and joints is None:
        raise UserError("give --dof N, --joints LETTERS or --robot NAME (see symne verify -h)")
    if robot is not None and formulation != "world":
        raise UserError("--formulation: a robot is verified in its own frames; drop --formulation")
    if robot is not None and planar:
        raise UserError("--planar: applies to general chains; a robot's planarity is detected")
    if joints is not None and (not joints or set(joints.upper()) - {"R", "P"}):
        raise UserError(f"--joints {joints}: expected letters R (revolute) and P (prismatic), such as RRPR")
    if jobs < 1:
        raise UserError(f"--jobs {jobs}: expected at least 1")
    if trials < 1:
        raise UserError(f"--trials {trials}: expected at least 1")
    certificates = None
    if certificates_dir is not None:
        certificates = Path(certificates_dir)
        if certificates.exists() and not certificates.is_dir():
            raise UserError(f"--certificates {certificates}: exists and is not a folder")
    variants = _parse_variants(variants_text)
    model = _load(robot) if robot is not None else None

    from ..verify import verify_variants

    bar = _Progress(enabled=not no_progress)
    try:
        report = verify_variants(
            dof,
            joints.upper() if joints else None,
            robot=model,
            engine=engine,
            formulation=formulation,
            backend=backend,
            planar=planar,
            variants=variants,
            trials=trials,
            seed=seed,
            jobs=jobs,
            exhaustive=not quick,
            split=not no_split,
            progress=bar,
        )
    except ValueError as exc:
        raise UserError(str(exc)) from None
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
