"""The paper-versus-reproduction report, as Markdown."""
from __future__ import annotations

import math

from .study import headline

CITATION = ("S. M. Ofochebe, C. G. Ozoegwu, S. O. Enibe, \"Performance evaluation of vehicle front structure "
            "in crash energy management using lumped mass spring system\", Adv. Model. Simul. Eng. Sci. 2:2 "
            "(2015), doi:10.1186/s40323-015-0020-1")


def _num(value, digits=4):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float) and math.isinf(value):
        return "never"
    return f"{value:.{digits}g}"


def _interval(low, high):
    lo = "" if low is None or math.isnan(low) else f"{low:g}"
    hi = "" if high is None or math.isnan(high) else f"{high:g}"
    if lo and hi:
        return f"[{lo}, {hi}]" if lo != hi else f"= {lo}"
    return f"≥ {lo}" if lo else f"≤ {hi}"


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


AMBIGUITIES = {
    "unloading": "ambiguity 1, how members unload after yield",
    "bottoming": "ambiguity 2, what a fully compressed member does",
}


def responsible(claim_id, study, options):
    """Which of the paper's ambiguities a failing claim hinges on, from the variant study.

    Returns a sentence: the readings under which the claim holds and the option that has to
    change from `options` to get there (or that no reading makes it hold).
    """
    holding = [tuple(v.split("/")) for v in study.holds.columns if study.holds.loc[claim_id, v]]
    if not holding:
        return "holds under no unloading/bottoming reading: not explained by these ambiguities"
    names = ", ".join(f"`{u}/{b}`" for u, b in holding)
    by_bottoming = any(u == options.unloading for u, _ in holding)  # changing bottoming alone suffices
    by_unloading = any(b == options.bottoming for _, b in holding)
    if by_bottoming and by_unloading:
        cause = f"either {AMBIGUITIES['unloading']}, or {AMBIGUITIES['bottoming']}"
    elif by_bottoming:
        cause = AMBIGUITIES["bottoming"]
    elif by_unloading:
        cause = AMBIGUITIES["unloading"]
    else:
        cause = "both ambiguities at once (1, unloading, and 2, bottoming)"
    return f"holds under {names}: hinges on {cause}"


def claims_rows(evaluation, study, options):
    """Rows of the claims table; a failing claim says which ambiguity it hinges on."""
    rows = []
    for claim_id, c in evaluation.iterrows():
        why = "" if c["holds"] else responsible(claim_id, study, options)
        rows.append([c["statement"], c["mode"], _num(c["paper"]), _num(c["ours"]), _num(c["difference"], 3),
                     f"{_interval(c['low'], c['high'])} {c['unit']}", "yes" if c["holds"] else "**no**", why])
    return rows


def build(results, options, evaluation, study, sensitivity, figures):
    """The report as Markdown text.

    Parameters
    ----------
    results : dict
        ``{mode: CrashResult}`` under the chosen options.
    options : lms.Options
    evaluation : pandas.DataFrame
        `lms.claims.evaluate` of those results.
    study : lms.study.VariantStudy
    sensitivity : pandas.DataFrame
        `lms.study.sensitivity` output.
    figures : dict
        ``{caption: relative path}`` of the figures to show.
    """
    out = [f"# Paper versus reproduction\n\nSource: {CITATION}.\n"]
    first = next(iter(results.values()))
    out.append(f"Options: unloading `{options.unloading}`, bottoming `{options.bottoming}` (stiff factor "
               f"{options.stiff_factor:g}), dt {options.dt_s:g} s, {options.t_end_s * 1000:g} ms; γ {first.design.gamma:g}, "
               f"V0 {first.design.v0_mps:g} m/s, E0 {first.e0_j / 1000:.1f} kJ (contact loss {first.contact_loss_j:.0f} J).\n")
    held = int(evaluation["holds"].sum())
    out.append(f"**{held} of {len(evaluation)} claims hold.** The paper's Table 1 values are the energy indices λ "
               "that tune the springs (inputs); the simulated energy each member absorbs is reported beside them, "
               "and where they differ the claim fails. No parameter was tuned to match a number.\n")

    out.append("## Headline numbers\n")
    keys = ["peak_body_decel_g", "peak_time_ms", "body_stop_ms", "front_share", "kinetic_energy_fraction_end",
            "energy_closure_error"]
    heads = {mode: headline(r) for mode, r in results.items()}
    out.append(_table(["quantity"] + list(results), [[k] + [_num(heads[m][k]) for m in results] for k in keys]) + "\n")

    out.append("## Claims\n")
    out.append(_table(["claim", "mode", "paper", "ours", "ours − paper", "accepted", "holds", "if not, why"],
                      claims_rows(evaluation, study, options)) + "\n")
    failing = evaluation[~evaluation["holds"]]
    never = [cid for cid in failing.index if not study.holds.loc[cid].any()]
    out.append(f"{len(failing)} claims fail under the chosen options; {len(never)} of them fail under every one of "
               f"the {study.holds.shape[1]} readings of the ambiguities, so no choice of unloading or bottoming law "
               "explains them: " + (", ".join(f"`{c}`" for c in never) or "none") + ".\n")

    out.append("## Table 1 beside the simulation\n")
    for mode, r in results.items():
        m = r.members
        rows = [[row["name"], f"{100 * row['lambda']:.1f}", f"{100 * row['energy_fraction']:.1f}",
                 f"{100 * row['difference']:+.1f}"] for _, row in m.iterrows()]
        out.append(f"**{mode}** (share of E0, %)\n\n" + _table(["member", "λ (input)", "absorbed", "difference"], rows) + "\n")

    out.append("## Interpretation variant study\n")
    t = study.table
    rows = [[f"`{r['unloading']}`", f"`{r['bottoming']}`", r["score"], r["quantitative"], r["qualitative"],
             _num(r["miss"], 3), _num(r["normal_peak_body_decel_g"]), _num(r["reversed_peak_body_decel_g"]),
             _num(r["normal_front_share"], 3), _num(r["normal_kinetic_energy_fraction_end"], 3)]
            for _, r in t.iterrows()]
    out.append(_table(["unloading", "bottoming", "claims held", "quantitative", "qualitative", "miss",
                       "peak normal [g]", "peak reversed [g]", "front share normal", "KE end normal"], rows) + "\n")
    best = study.best
    out.append(f"Best-scored reading: unloading `{best[0]}`, bottoming `{best[1]}` (ties broken by the smaller miss: "
               "the distance of the failing claims outside their intervals, in interval widths).\n")

    out.append("## Sensitivity\n")
    rows = [[r["parameter"], _num(r["value"]), r["mode"], _num(r["peak_body_decel_g"]), _num(r["front_share"], 3),
             _num(r["kinetic_energy_fraction_end"], 3)] for _, r in sensitivity.iterrows()]
    out.append(_table(["parameter", "value", "mode", "peak [g]", "front share", "KE end"], rows) + "\n")

    out.append("## Figures\n")
    for caption, path in figures.items():
        out.append(f"**{caption}**\n\n![{caption}]({path})\n")
    return "\n".join(out)
