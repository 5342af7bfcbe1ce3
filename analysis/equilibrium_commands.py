"""The equilibrium subcommands of `autogyro`: equilibria, calibrate, validate, linearize."""

from __future__ import annotations

from .paper import ADMISSIBLE_BETA_RANGE_DEG, MU_TARGETS, REFERENCE_TETHER_M, REFERENCE_WIND_M_S

_MUS = ", ".join(f"{mu:g}" for _, mu in MU_TARGETS)
_BETAS = ", ".join(f"{beta:g}" for beta, _ in MU_TARGETS)
_ADMISSIBLE = "{:g}-{:g}".format(*ADMISSIBLE_BETA_RANGE_DEG)


def register(sub) -> None:
    """Adds the four subcommands to the `autogyro` subparsers `sub`."""
    from . import calibrate_cli, equilibria_cli, linearize_cli, validate_cli

    commands = (
        ("equilibria", equilibria_cli,
         "sweep equilibria over beta, wind and tether length; CSV and the paper's figures",
         "Finds the periodic steady state the attitude controller holds (beta = beta_r, "
         "y_c = 0) at every (beta, V_w, l_t) of the grid and writes DIR/equilibria.csv (one row "
         "per point, units in the header; points that do not converge carry their status and "
         "reason instead of numbers), DIR/tether_profiles.csv and the figures "
         "tether_profiles.png, equilibria_wind.png, equilibria_tether.png. VALUES is "
         "START:STOP:STEP (STOP included) or a comma list. The defaults are the paper's three "
         "equilibrium figures."),
        ("calibrate", calibrate_cli,
         "fit blade chord and collective pitch to the paper's tip-speed ratios",
         "Searches chord (solidity 0.02-0.10) and collective pitch (0-8 deg) for the best "
         f"match to mu = {_MUS} at beta = {_BETAS} deg (V_w = {REFERENCE_WIND_M_S:g} m/s, "
         f"l_t = {REFERENCE_TETHER_M:g} m) among blades that fly at every beta {_ADMISSIBLE} deg "
         "with the tether clear of the ground: coarse grid, trade-off frontier (scipy secant per "
         "chord), balanced choice, verification. About 20 minutes on 2 cores (4 with "
         "--grid-from)."),
        ("validate", validate_cli,
         "check docs/model.md §12's equilibrium trends and write the pass/fail report",
         "Runs the default equilibrium sweep (or reads --csv) and writes a Markdown table, "
         "one line per docs/model.md §12 trend with its criterion, its numbers and PASS/FAIL. "
         "Exits 1 if a trend fails."),
        ("linearize", linearize_cli,
         "linear model at a periodic equilibrium: multiblade-averaged LTI, modes, Floquet",
         "Linearizes the 52-state model along the rotors' periodic orbit at the equilibrium "
         "(beta, V_w, l_t): multiblade (Coleman) coordinates, averaged over revolutions; "
         "inputs the four braking torques, outputs attitude, position and tension. Writes "
         "DIR/linear_model.npz (A, B, C, D and names, for python-control's StateSpace), "
         "DIR/modes.csv, DIR/closed_loop_modes.csv (the paper's PI loops closed), "
         "DIR/floquet.csv, and checks the model against the nonlinear one on a brake pulse."),
    )
    for name, module, help_text, description in commands:
        parser = sub.add_parser(name, help=help_text, description=description)
        module.add_arguments(parser)
        parser.set_defaults(run=module.main)
