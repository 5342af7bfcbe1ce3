"""The paper's reference numbers (Noboni & Das, MECC 2026), each defined once.

Calibration fits to MU_TARGETS; validation checks the trends the paper reports against these
numbers. The last two names are not the paper's: they are the rules this project reads the paper
by (docs/model.md §12), kept here so that calibration and validation share them.
"""

from __future__ import annotations

REFERENCE_WIND_M_S = 10.0
"""The paper's operating point, wind speed V_w: section Simulation Results (Figs. RS1 and
Rs2_states, the pitch step), Fig. eqbvis, and the fixed V_w of Fig. beta_muTxz_ltvary."""

REFERENCE_TETHER_M = 1000.0
"""The paper's operating point, tether length l_t: section Simulation Results (Figs. RS1 and
Rs2_states), Fig. eqbvis, and the fixed l_t of Fig. beta_muTxz_vwvary."""

ALTITUDE_PEAK_BETA_DEG = 7.0
"""The pitch at which the equilibrium altitude z_c is largest ("near beta = 7 deg"), at the
operating point: subsection Characteristics of Equilibria, Fig. eqbvis."""

MU_AT_ALTITUDE_PEAK = 0.17
"""The tip-speed ratio at that maximum: subsection Characteristics of Equilibria, Fig. eqbvis."""

MU_TARGETS = ((4.5, 0.23), (5.0, 0.21), (ALTITUDE_PEAK_BETA_DEG, MU_AT_ALTITUDE_PEAK))
"""(beta deg, mu): the paper's tip-speed ratios at the operating point, mu averaged over the four
rotors. 0.23 at 4.5 deg and 0.21 at 5 deg: section Simulation Results, Fig. Rs2_states(d); 0.17 at
7 deg: the altitude maximum above. The calibration fits to these three only (docs/model.md §12)."""

MU_VALID_RANGE = (0.1, 0.5)
"""The range of mu inside which momentum theory holds, which the paper's mu stays in: section
Simulation Results (after Fig. Rs2_states)."""

MU_GOAL = 0.01
"""Not the paper's: how close the model's mu must come to each MU_TARGETS value, |mu - paper| <=
MU_GOAL (the calibration's goal, docs/calibration.md, and the validation's criterion)."""

ADMISSIBLE_BETA_RANGE_DEG = (4.5, 9.0)
"""Not the paper's: docs/model.md §12's admissibility rule, the vehicle flies at every beta in this
range at the operating point with the tether clear of the ground."""
