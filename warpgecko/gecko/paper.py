"""The values Sauer (2009) reports, in one table, for comparison with our results (never as inputs).

Keys follow the names of our results (units in the key). Sources: section 5 (spatula, Fig. 7),
section 6 (seta, Figs. 8-11), table 2 and ``shared/NOTES.md`` (H_sp: the table's "670 um" is a typo
for 670 nm). The paper gives no geometry of the soft seta beyond its scaling rule, so the soft table
holds its curve only.
"""
from __future__ import annotations

SPATULA = {
    "P_max_nN": 7.9,  # pull-off force, max of P(u)
    "u_jump_off_nm": 180.0,  # "about 180 nm"
    "u_release_nm": 180.0,
    "H_sp_nm": 670.0,  # clamp height at state B (P = 0)
    "pad_area_um2": 0.055,  # "about 0.055"
    "rigid_pulloff_uN": 6.8,  # max |T| of eq. (21) times the pad area
}

STIFF_SETA = {
    "P_max_uN": 0.44,
    "u_at_P_max_um": 3.0,
    "upper_bound_uN": 2.02,  # 256 x 7.9 nN
    "L_se_um": 93.26,  # side-view extent of the seta
    "L_sh_um": 64.84,  # shaft segment
}

SOFT_SETA = {
    "P_max_uN": 0.42,
    "u_at_P_max_um": 25.0,
    "upper_bound_uN": 2.02,
}

EXPERIMENT = {"spatula_pulloff_nN": 10.0, "seta_pulloff_uN": 40.0}


def seta(soft: bool) -> dict:
    """The paper's values for the soft (``soft=True``) or the stiff seta."""
    return dict(SOFT_SETA if soft else STIFF_SETA)
