"""A test double of ``warpgecko.gecko.spatula_batch.run_batch`` for the study machinery (chunks,
resumption, Dask, tables): the same signature and keys, its numbers a deterministic function of
each copy's parameters (the stored paper-mesh run with P scaled by A_H / 0.1 aJ and u by
L_sp / 1000 nm), a copy with E < 0.01 GPa failed. The physics is tested with the real run_batch."""
import json
from pathlib import Path

from warpgecko.gecko.presets import spatula_settings

STORED = json.loads((Path(__file__).parent / "data" / "spatula_pulloff_paper.json").read_text())
S = STORED["summary"]
#: copies run by this process (a resumed study must not run the finished chunks' copies again)
CALLS = []
#: a copy with this A_H raises KeyboardInterrupt (an interrupted study), None: none
INTERRUPT_AT_A_H = None


def run_batch(params, accuracy="fast", device=None, progress=True, **overrides):
    spatula_settings(accuracy, **overrides)
    out = []
    for p in params:
        if INTERRUPT_AT_A_H is not None and p.A_H == INTERRUPT_AT_A_H:
            raise KeyboardInterrupt
        CALLS.append(p)
        if p.E < 0.01:
            out.append({"status": "failed", "reason": f"NotConverged: E = {p.E} GPa (the double fails it)"})
            continue
        f, g = p.A_H / 0.1, p.L_sp / 1000.0
        law = dict(STORED["tip_law"])
        law["coef"] = {k: [c * f for c in v] for k, v in law["coef"].items()}
        law["P_max_nN"] = law["P_max_nN"] * f
        r = {k: S[k] * (f if k.startswith("P_") else g) for k in ("P_max_nN", "u_at_P_max_nm", "u_jump_off_nm",
                                                                   "u_release_nm", "u_free_nm", "u_jump_to_contact_nm")}
        r.update(H_sp_nm=S["H_sp_nm"] + (p.alpha_sp_deg - 60.0), pad_area_um2=p.pad_area_um2(),
                 rigid_pulloff_uN=p.rigid_pulloff_uN(), n_rows=len(STORED["curve"]["u_nm"]), iterations_total=0)
        r["states"] = {s: {"u_nm": v["u_nm"] * g, "P_nN": v["P_nN"] * f} for s, v in S["states"].items()}
        out.append(dict(r, tip_law=law, status="ok", reason=""))
    return out
