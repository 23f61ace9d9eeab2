#!/usr/bin/env python3
"""The report of Topple runs and sweeps: report.py DIR [DIR ...]

For each DIR (a run directory with summary.json, or a sweep folder with sweep.csv) writes DIR/report.md
and DIR/report.html: one self-contained page (its PNGs embedded as data URIs, no network, no script) and
its Markdown twin (the PNGs linked by their path in DIR). A slope run's page has its results side by side
with the seed paper's PFC3D model and the centrifuge test it reproduces, and says by how much they differ;
a lab test's page compares with the seed's Table 3; a sweep's page has the table of points and the mean,
standard deviation and count per group. `topple report` runs this script. Needs only the standard library.
"""
import base64
import csv
import html
import json
import math
import os
import sys

# The seed paper (section 3.1.4, Tables 2-3) and the centrifuge test (Adhikary & Dyskin 2007) it reproduces.
PAPER_SLOPE = {
    "collapse_g": ("92 g", 92.0, "80-85 g", (80.0, 85.0)),
    "failure_surface_angle_deg": ("12.95°", 12.95, "12-20°", (12.0, 20.0)),
    "failure_mode": ("flexural (10 mm joints)", "flexural", "flexural", "flexural"),
}
# The submerged cases (seed sections 3.2 and 4.1, Figure 11): still water 72 g with the softened rock; a flow
# "decreases the stability" (Figure 11A; the text gives no value) and cracks start earlier.
PAPER_STILL_G = 72.0


def condition(s):
    """'dry', 'still' or 'flow (1 m/s)' from a slope summary's flow block."""
    flow = s.get("flow")
    if not isinstance(flow, dict):
        return "dry"
    if not flow.get("inflow"):
        return "still"
    v = flow.get("inlet_velocity")
    return f"flow ({fmt(v)} m/s)" if isinstance(v, (int, float)) else "flow"


def paper_collapse(cond):
    """The seed's collapse load for a condition and what the text says: (text, value or None, test text, range)."""
    if cond == "dry":
        return "92 g", 92.0, "80-85 g", (80.0, 85.0)
    if cond == "still":
        return "72 g (softened rock, Table 5)", PAPER_STILL_G, "–", None
    return "below still water's 72 g (Fig. 11A, no value given)", None, "–", None


PAPER_LAB = {  # Table 3: target (actual rock) and the paper's numerical value
    "young_modulus": ("E", 2.4e9, 2.44e9, 1e-9, "GPa"),
    "poisson_ratio": ("ν", 0.16, 0.163, 1.0, ""),
    "ucs": ("UCS", 5.6e6, 5.604e6, 1e-6, "MPa"),
    "tensile_strength": ("σt (Brazilian)", 1.4e6, 1.432e6, 1e-6, "MPa"),
}
PLOTS = ["slope.png", "slope_gauges.png", "slope_stages.png", "flow.png", "stress_strain.png", "specimen.png", "heap.png",
         "cracks.png", "energies.png"]


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except Exception:
        return None


def fmt(v, digits=4):
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "–"
        if v.is_integer() and abs(v) < 1e15:
            return f"{int(v):,}"
        return f"{v:.{digits}g}"
    return str(v)


def differ(ours, ref):
    """'+9.8 %' of ours against a number, or 'within' / 'x below' against a range."""
    if not isinstance(ours, (int, float)) or isinstance(ours, bool):
        return "–"
    if isinstance(ref, tuple):
        lo, hi = ref
        if lo <= ours <= hi:
            return "within the range"
        edge = lo if ours < lo else hi
        return f"{100 * (ours - edge) / edge:+.1f} % from the range's {'low' if ours < lo else 'high'} end"
    return f"{100 * (ours - ref) / ref:+.1f} %"


class Page:
    """The same content as Markdown and as HTML."""

    def __init__(self, title):
        self.md = [f"# {title}", ""]
        self.html = [f"<h1>{html.escape(title)}</h1>"]

    def heading(self, text):
        self.md += [f"## {text}", ""]
        self.html.append(f"<h2>{html.escape(text)}</h2>")

    def para(self, text):
        self.md += [text, ""]
        self.html.append(f"<p>{html.escape(text)}</p>")

    def table(self, header, rows):
        self.md.append("| " + " | ".join(header) + " |")
        self.md.append("|" + "---|" * len(header))
        for r in rows:
            self.md.append("| " + " | ".join(str(c) for c in r) + " |")
        self.md.append("")
        h = "".join(f"<th>{html.escape(str(c))}</th>" for c in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
        self.html.append(f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>")

    def image(self, folder, rel, caption):
        path = os.path.join(folder, rel)
        if not os.path.exists(path):
            return
        self.md += [f"![{caption}]({rel})", ""]
        with open(path, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        self.html.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def write(self, folder, title):
        with open(os.path.join(folder, "report.md.tmp"), "w") as f:
            f.write("\n".join(self.md).rstrip() + "\n")
        os.replace(os.path.join(folder, "report.md.tmp"), os.path.join(folder, "report.md"))
        style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
                 "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;"
                 "text-align:left}th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}")
        page = (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
                f"<style>{style}</style></head><body>" + "\n".join(self.html) + "</body></html>\n")
        with open(os.path.join(folder, "report.html.tmp"), "w") as f:
            f.write(page)
        os.replace(os.path.join(folder, "report.html.tmp"), os.path.join(folder, "report.html"))


def slope_section(page, s):
    cond = condition(s)
    page.heading(f"Against the paper and the centrifuge test ({cond})")
    rows = []
    for key, label in (("collapse_g", "collapse load"), ("failure_surface_angle_deg", "failure surface to the joints' normal"),
                       ("failure_mode", "failure mode")):
        ours = s.get(key)
        pd, pv, td, tv = PAPER_SLOPE[key]
        if key == "collapse_g":
            pd, pv, td, tv = paper_collapse(cond)
        elif cond != "dry" and key == "failure_surface_angle_deg":
            # seed 4.1: in water the angle "becomes small", the flow speed has no clear effect; no value given
            pd, pv, td, tv = "smaller than dry (Fig. 12, no value given)", None, "–", None
        if key == "failure_mode":
            rows.append([label, fmt(ours), pd, td, "same" if ours == pv else "differs", "same" if ours == tv else "differs"])
        else:
            unit = " g" if key == "collapse_g" else "°"
            rows.append([label, fmt(ours) + (unit if ours is not None else ""), pd, td,
                         differ(ours, pv) if pv is not None else "–", differ(ours, tv) if tv is not None else "–"])
    page.table(["quantity", "this run", "seed's PFC3D", "centrifuge test", "vs PFC3D", "vs test"], rows)
    sl = s.get("slope", {}) if isinstance(s.get("slope"), dict) else {}
    fs = s.get("failure_surface", {}) if isinstance(s.get("failure_surface"), dict) else {}
    page.para("The paper's model has 25,555 balls of radius 1.5-3.0 mm and 10 mm joint spacing, ball density "
              "2380 kg/m3. Where this run differs in size, spacing or density, compare with care: the collapse "
              "load scales about as 1 / (unit weight) and, for flexure, as column thickness / height^2 "
              "(docs/VALIDATION.md \"The dry slope\").")
    page.heading("This run")
    page.table(["item", "value"], [
        ["balls (fixed)", f"{fmt(sl.get('balls'))} ({fmt(sl.get('fixed_balls'))})"],
        ["height, face angle", f"{fmt(sl.get('height'))} m, {fmt(sl.get('face_angle_deg'))}°"],
        ["side-wall gap", f"{fmt(sl.get('thickness'))} m"],
        ["ball density; bulk density; unit weight",
         f"{fmt(s.get('ball_density'))} kg/m3; {fmt(s.get('bulk_density'))} kg/m3; {fmt(s.get('bulk_unit_weight'))} kN/m3"],
        ["collapse rule; last stage held back by cracks", f"{fmt(s.get('collapse_rule'))}; {fmt(s.get('stage_cracking'))}"],
        ["the crest (A) first moved the early stop's fraction of the height at",
         f"{fmt(s.get('displacement_collapse_g'))} g"],
        ["stages; loading cycles", f"{fmt(s.get('stages'))}; {fmt(s.get('loading_cycles'))}"],
        ["first crack", f"stage {fmt(s.get('first_crack_stage'))} ({fmt(s.get('first_crack_g'))} g)"],
        ["cracks: tension, shear; rock, joints",
         f"{fmt(s.get('cracks_tension'))}, {fmt(s.get('cracks_shear'))}; {fmt(s.get('cracks_matrix'))}, {fmt(s.get('cracks_joint'))}"],
        ["displacement of A, B at the end", f"{fmt(1e3 * s['displacement_A'] if isinstance(s.get('displacement_A'), float) else None)} mm, "
                                            f"{fmt(1e3 * s['displacement_B'] if isinstance(s.get('displacement_B'), float) else None)} mm"],
        ["failure surface: Theil-Sen; r²; columns used / toppled / all",
         f"{fmt(fs.get('robust_angle_deg'))}°; {fmt(fs.get('r_squared'))}; {fmt(fs.get('columns_used'))} / "
         f"{fmt(fs.get('columns_toppled'))} / {fmt(fs.get('columns_total'))}"],
        ["the rock's crack band of the collapse stage (as the seed measured it): angle, Theil-Sen; r²; cracks",
         f"{fmt((s.get('crack_band') or {}).get('angle_deg'))}°, {fmt((s.get('crack_band') or {}).get('robust_angle_deg'))}°; "
         f"{fmt((s.get('crack_band') or {}).get('r_squared'))}; {fmt((s.get('crack_band') or {}).get('cracks_used'))}"],
        ["failure surface: height at the toe above the toe; ends on",
         f"{fmt(1e3 * (fs['z_at_toe'] - sl['z_base']) if isinstance(fs.get('z_at_toe'), float) and 'z_base' in sl else None)} mm; "
         f"{fmt(fs.get('ends_on'))}"],
        ["wall time (this session), threads", f"{fmt(s.get('wall_seconds'))} s, {fmt(s.get('threads'))}"],
    ])
    flow = s.get("flow")
    if isinstance(flow, dict):
        page.heading("Water")
        page.table(["item", "value"], [
            ["condition; inlet velocity", f"{cond}; {fmt(flow.get('inlet_velocity'))} m/s"],
            ["solid fraction; submerged unit weight",
             f"{fmt(s.get('solid_fraction'))}; {fmt(s.get('submerged_unit_weight'))} kN/m3 (the rock's gamma - gamma_w: 13.99)"],
            ["flow developed around the frozen slope at 1 g",
             f"{fmt(flow.get('developed_time'))} s of fluid time, {fmt(flow.get('developed_steps'))} steps, "
             f"{'steady' if flow.get('steady') else 'not steady'} (change {fmt(flow.get('velocity_change_rate'))} /s)"],
        ])


def lab_section(page, s):
    page.heading("Against the seed's Table 3")
    rows = []
    for key, (label, target, paper, scale, unit) in PAPER_LAB.items():
        if key in s and isinstance(s[key], (int, float)):
            rows.append([label, f"{fmt(s[key] * scale)} {unit}", f"{fmt(target * scale)} {unit}", f"{fmt(paper * scale)} {unit}",
                         differ(s[key], target)])
    page.table(["quantity", "this specimen", "the rock (target)", "seed's PFC3D", "vs target"], rows)
    page.para("One specimen scatters (docs/VALIDATION.md \"Calibration\"): the calibration compares the means of "
              "5 prisms and 10 discs with the targets.")


def run_report(folder):
    s = read_json(os.path.join(folder, "summary.json"))
    if not isinstance(s, dict):
        return False
    title = f"Topple run: {s.get('case', os.path.basename(folder))}"
    page = Page(title)
    page.para(f"Run directory {os.path.abspath(folder)}: {fmt(s.get('particles'))} balls, {fmt(s.get('steps'))} steps.")
    if "collapse_g" in s:
        slope_section(page, s)
    elif any(k in s for k in PAPER_LAB):
        lab_section(page, s)
    page.heading("Plots")
    for p in PLOTS:
        page.image(folder, os.path.join("plots", p), p)
    page.write(folder, title)
    return True


def group_values(g):
    """A sweep group's varied values as 'key = value, ...' (or '(the case)')."""
    return ", ".join(f"{k} = {v}" for k, v in g.get("values", {}).items()) or "(the case)"


def mean_sd(st, count=False):
    """'mean ± sd' of a group statistic (with '(count)')."""
    st = st or {}
    text = f"{fmt(st.get('mean'))} ± {fmt(st.get('sd'))}"
    return text + f" ({fmt(st.get('count'))})" if count else text


def group_modes(g):
    return ", ".join(f"{k} {v}" for k, v in g.get("failure_modes", {}).items()) or "–"


def sweep_report(folder):
    path = os.path.join(folder, "sweep.csv")
    if not os.path.exists(path):
        return False
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    s = read_json(os.path.join(folder, "summary.json")) or {}
    title = f"Topple sweep: {os.path.basename(os.path.abspath(folder))}"
    page = Page(title)
    page.para(f"Sweep file {s.get('sweep', '?')} over {s.get('case', '?')}: {fmt(s.get('points'))} points, "
              f"{fmt(s.get('points_done'))} done, {fmt(s.get('seeds'))} seeds per group ({s.get('combine', '?')}).")
    page.heading("Per group: mean, standard deviation (n - 1), count over the seeds")
    grows = []
    for g in s.get("groups", []):
        grows.append([group_values(g), mean_sd(g.get("collapse_g"), True),
                      mean_sd(g.get("failure_surface_angle_deg"), True), group_modes(g)])
    page.table(["values", "collapse g", "failure surface [deg]", "modes"], grows)
    page.para("The seed's PFC3D model: collapse at 92 g, failure surface 12.95°, flexural; the centrifuge test: "
              "80-85 g, 12-20°.")
    page.heading("Points")
    if rows:
        page.table(rows[0], rows[1:])
    page.write(folder, title)
    return True


def read_stages(folder):
    """stages.csv as {column: [float or str]} (None when absent)."""
    path = os.path.join(folder, "stages.csv")
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = {}
    for r in rows:
        for k, v in r.items():
            try:
                out.setdefault(k, []).append(float(v))
            except (TypeError, ValueError):
                out.setdefault(k, []).append(v)
    return out


def pyplot():
    """matplotlib.pyplot on the Agg backend, or None when matplotlib is not there (the pages then go without
    figures)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception:
        return None
    return plt


def save_figure(plt, fig, path):
    """Lays out and writes a figure (the folder made if needed) and frees it."""
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def study_figure(runs, path):
    """The seed's Figure 11 from our runs: (A) collapse load per run, (B) cracks, (C) A and (D) B against g."""
    plt = pyplot()
    if plt is None:
        return False
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    names = [name for name, _, _ in runs]
    collapse = [s.get("collapse_g") if isinstance(s.get("collapse_g"), (int, float)) else 0 for _, s, _ in runs]
    ax[0, 0].bar(range(len(runs)), collapse, color="tab:blue")
    for i, (_, s, _) in enumerate(runs):
        _, pv, _, tv = paper_collapse(condition(s))
        if pv is not None:
            ax[0, 0].plot([i - 0.4, i + 0.4], [pv, pv], "k--", lw=1.5)
        if tv is not None:
            ax[0, 0].fill_between([i - 0.4, i + 0.4], tv[0], tv[1], color="0.8", zorder=0)
    ax[0, 0].set_xticks(range(len(runs)))
    ax[0, 0].set_xticklabels(names, rotation=15, fontsize=8)
    ax[0, 0].set_ylabel("collapse load [g]")
    ax[0, 0].set_title("(A) collapse load (dashed: the seed's PFC3D; grey: the centrifuge test)", fontsize=9)
    for name, s, st in runs:
        if not st or "g" not in st:
            continue
        ax[0, 1].plot(st["g"], st["cracks"], "o-", ms=3, label=name)
        for panel, key in ((ax[1, 0], "disp_A"), (ax[1, 1], "disp_B")):
            if key in st:
                panel.plot(st["g"], [1e3 * v for v in st[key]], "o-", ms=3, label=name)
    ax[0, 1].set_title("(B) cracks against g (stage ends)", fontsize=9)
    ax[0, 1].set_ylabel("cracks")
    ax[1, 0].set_title("(C) horizontal displacement of A (crest edge)", fontsize=9)
    ax[1, 1].set_title("(D) horizontal displacement of B (face, mid-height)", fontsize=9)
    for panel in (ax[0, 1], ax[1, 0], ax[1, 1]):
        panel.set_xlabel("g")
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize=8)
    ax[1, 0].set_ylabel("mm")
    ax[1, 1].set_ylabel("mm")
    save_figure(plt, fig, path)
    return True


def read_sweep(folder):
    """(summary.json, rows of sweep.csv) of a sweep folder, or None."""
    path = os.path.join(folder, "sweep.csv")
    s = read_json(os.path.join(folder, "summary.json"))
    if not os.path.exists(path) or not isinstance(s, dict) or "groups" not in s:
        return None
    with open(path, newline="") as f:
        return s, list(csv.DictReader(f))


def difference_se(a, b):
    """The standard error of the difference of two groups' means (each {mean, sd, count} over its packing seeds);
    None when either has fewer than two points."""
    if not a or not b or a.get("count", 0) < 2 or b.get("count", 0) < 2 or a.get("sd") is None or b.get("sd") is None:
        return None
    return math.sqrt(a["sd"] ** 2 / a["count"] + b["sd"] ** 2 / b["count"])


def beyond_noise(a, b):
    """Whether two groups' mean collapse loads differ by more than twice the standard error of the difference
    (the packing seeds' noise); None when either has fewer than two points."""
    se = difference_se(a, b)
    if se is None:
        return None
    return abs(a["mean"] - b["mean"]) > 2 * se if se > 0 else a["mean"] != b["mean"]


def sweep_figure(name, s, rows, path):
    """Collapse load, first crack and damaged zone's height against the varied value (the seed's Figures 13-14):
    each point, and the group means with their standard deviation."""
    plt = pyplot()
    if plt is None:
        return False
    keys = [k for k in s.get("keys", []) if len({r.get(k) for r in rows}) > 1]
    if len(keys) != 1:
        return False
    key = keys[0]

    def num(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return None
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for panel, col, group_key, label in ((ax[0], "collapse_g", "collapse_g", "collapse load [g]"),
                                         (ax[1], "first_crack_g", "first_crack_g", "first crack [g]"),
                                         (ax[2], "damaged_zone_height", "damaged_zone_height",
                                          "damaged zone: median height above the toe [m]")):
        xs = [num(r.get(key)) for r in rows if num(r.get(col)) is not None]
        ys = [num(r.get(col)) for r in rows if num(r.get(col)) is not None]
        panel.plot(xs, ys, "o", color="0.6", ms=4, label="packings")
        gx, gm, gs = [], [], []
        for g in s["groups"]:
            st = g.get(group_key) or {}
            if st.get("mean") is not None and num(g["values"].get(key)) is not None:
                gx.append(num(g["values"][key]))
                gm.append(st["mean"])
                gs.append(st.get("sd") or 0)
        if gx:
            panel.errorbar(gx, gm, yerr=gs, fmt="s-", color="tab:blue", capsize=4, label="mean +- sd")
        panel.set_xlabel(key)
        panel.set_ylabel(label)
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize=8)
    fig.suptitle(f"{name}: against {key}")
    save_figure(plt, fig, path)
    return True


def energy_figure(runs, path):
    """The seed's Figure 10 from our runs: (A) kinetic, (B) friction and (C) strain energy, (D) cracks, against g
    (stage ends, stages.csv). Runs without the energy columns are left out; False when none has them."""
    have = [(name, st) for name, _, st in runs if st and "g" in st and "e_kinetic" in st]
    if not have:
        return False
    plt = pyplot()
    if plt is None:
        return False
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    for name, st in have:
        g = st["g"]
        strain = [sum(st[k][i] for k in ("e_strain", "e_bond_strain", "e_joint_strain") if k in st)
                  for i in range(len(g))]
        ax[0, 0].plot(g, st["e_kinetic"], "o-", ms=3, label=name)
        if "e_slip" in st:
            ax[0, 1].plot(g, st["e_slip"], "o-", ms=3, label=name)
        ax[1, 0].plot(g, strain, "o-", ms=3, label=name)
        if "cracks" in st:
            ax[1, 1].plot(g, st["cracks"], "o-", ms=3, label=name)
    titles = ("(A) kinetic energy [J]", "(B) friction energy: dissipated by slip [J]",
              "(C) strain energy: contacts, bonds and joints [J]", "(D) cracks")
    for panel, title in zip(ax.flat, titles):
        panel.set_title(title, fontsize=9)
        panel.set_xlabel("g")
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize=8)
    save_figure(plt, fig, path)
    return True


def study_sweeps(page, out, folders):
    """Each sweep among the folders: its groups beside the seed noise, and its figure."""
    for folder in folders:
        got = read_sweep(folder)
        if not got:
            continue
        s, rows = got
        name = os.path.basename(os.path.abspath(folder))
        page.heading(f"Sweep {name}: {', '.join(s.get('keys', [])) or 'seeds only'}")
        grows, groups = [], s.get("groups", [])
        for i, g in enumerate(groups):
            noise = beyond_noise(groups[i - 1].get("collapse_g"), g.get("collapse_g")) if i > 0 else None
            grows.append([group_values(g), mean_sd(g.get("collapse_g"), True),
                          mean_sd(g.get("failure_surface_angle_deg")), mean_sd(g.get("first_crack_g")),
                          mean_sd(g.get("damaged_zone_height")), group_modes(g),
                          "–" if noise is None else ("yes" if noise else "no")])
        page.table(["values", "collapse g", "failure surface [deg]", "first crack g", "damaged zone height [m]",
                    "modes", "collapse differs from the previous group beyond the seed noise"], grows)
        page.para("Beyond the seed noise: the two groups' mean collapse loads differ by more than twice the "
                  "standard error of the difference over their packings.")
        if sweep_figure(name, s, rows, os.path.join(out, "plots", f"sweep_{name}.png")):
            page.image(out, os.path.join("plots", f"sweep_{name}.png"), f"{name}: the seed's Figures 13-14 from it")


def seeds_sweep_condition(folder):
    """(condition, g step) of a sweep from its first finished point (the step from its stages.csv), or None."""
    for name in sorted(os.listdir(folder)):
        s = read_json(os.path.join(folder, name, "summary.json")) if name.startswith("point_") else None
        if isinstance(s, dict) and "collapse_g" in s:
            g = (read_stages(os.path.join(folder, name)) or {}).get("g", [])
            step = g[1] - g[0] if len(g) > 1 and all(isinstance(v, float) for v in g[:2]) else None
            return condition(s), step
    return None


def study_conditions(page, sweeps):
    """The seeds-only sweeps as conditions (dry, still water, a flow): each pair run with the same g step, its
    difference of mean collapse load against the seed noise (issue 14: which differences exceed it)."""
    groups = []
    for folder in sweeps:
        s, _ = read_sweep(folder)
        got = seeds_sweep_condition(folder) if not s.get("keys") and len(s.get("groups", [])) == 1 else None
        if got:
            groups.append((os.path.basename(os.path.abspath(folder)), got[0], got[1], s["groups"][0].get("collapse_g")))
    pairs = []
    for i, (na, ca, step_a, a) in enumerate(groups):
        for nb, cb, step_b, b in groups[i + 1:]:
            if ca == cb or step_a != step_b or not a or not b or a.get("mean") is None or b.get("mean") is None:
                continue
            se, noise = difference_se(a, b), beyond_noise(a, b)
            pairs.append([f"{na} ({ca}) − {nb} ({cb})", fmt(step_a), fmt(a["mean"] - b["mean"]), fmt(se),
                          fmt((a["mean"] - b["mean"]) / se) if se else "–",
                          "–" if noise is None else ("yes" if noise else "no")])
    if not pairs:
        return
    page.heading("The conditions over their packings")
    page.table(["difference of mean collapse load", "g step", "g", "standard error [g]", "in standard errors",
                "beyond the seed noise"], pairs)
    page.para("Each pair of seeds sweeps of different conditions loaded with the same g step: the difference of "
              "their mean collapse loads, and the standard error of that difference over their packings; beyond the "
              "seed noise where it exceeds two standard errors.")


def study_report(out, folders):
    """One page over several slope runs (dry, still water, flows): the seed's Figure 11 redrawn and one table
    beside the paper."""
    runs = []
    for folder in folders:
        if os.path.exists(os.path.join(folder, "sweep.csv")):
            continue  # a sweep: its own section below
        s = read_json(os.path.join(folder, "summary.json"))
        if isinstance(s, dict) and "collapse_g" in s:
            runs.append((s.get("case", os.path.basename(folder)), s, read_stages(folder)))
    sweeps = [f for f in folders if read_sweep(f)]
    if not runs and not sweeps:
        return False
    os.makedirs(out, exist_ok=True)
    title = "Topple study: the anti-dip slope dry, in still water and under a flow"
    page = Page(title)
    page.para("Runs: " + ", ".join(os.path.abspath(f) for f in folders) + ".")
    page.heading("Side by side with the seed paper")
    rows = []
    for name, s, st in runs:
        cond = condition(s)
        pd, pv, _, _ = paper_collapse(cond)
        rows.append([name, cond, fmt(s.get("particles")), fmt(s.get("collapse_g")), pd,
                     differ(s.get("collapse_g"), pv) if pv is not None else "–", fmt(s.get("first_crack_g")),
                     fmt(s.get("failure_surface_angle_deg")), fmt(s.get("crack_band_angle_deg")), fmt(s.get("failure_mode")),
                     fmt(s.get("submerged_unit_weight", s.get("bulk_unit_weight")))])
    page.table(["run", "condition", "balls", "collapse g", "seed's PFC3D", "vs seed", "first crack g",
                "failure surface [deg]", "crack band [deg]", "mode", "(submerged) unit weight kN/m3"], rows)
    page.para("The seed: dry 92 g (the centrifuge test 80-85 g), failure surface 12.95° (test 12-20°), flexural at "
              "10 mm joints; still water 72 g with the rock softened by 0.49; a flow lowers the collapse load "
              "below still water's and cracks start earlier (Figure 11); the failure-surface angle is smaller in "
              "water and not clearly changed by the flow speed (Figure 12). Runs of another size (the quick cases: "
              "balls and columns twice as coarse) are compared by their ratios, not their values "
              "(docs/VALIDATION.md \"The submerged slope\").")
    dry = [s for _, s, _ in runs if condition(s) == "dry" and isinstance(s.get("collapse_g"), (int, float))]
    if dry:
        base = dry[0]["collapse_g"]
        page.table(["run", "collapse g / dry", "seed's ratio"],
                   [[name, fmt(s["collapse_g"] / base) if isinstance(s.get("collapse_g"), (int, float)) else "–",
                     {"dry": "1", "still": f"{PAPER_STILL_G / 92.0:.3f} (72 / 92)"}.get(condition(s), "below still's")]
                    for name, s, _ in runs])
    if runs and study_figure(runs, os.path.join(out, "plots", "study.png")):
        page.image(out, os.path.join("plots", "study.png"),
                   "the seed's Figure 11 from these runs (C and D are its Figure 7's curves, A and B against g)")
    if runs and energy_figure(runs, os.path.join(out, "plots", "study_energy.png")):
        page.image(out, os.path.join("plots", "study_energy.png"), "the seed's Figure 10 from these runs")
    study_conditions(page, sweeps)
    study_sweeps(page, out, sweeps)
    for folder in folders:
        for p in ("slope.png", "flow.png"):
            rel = os.path.relpath(os.path.join(folder, "plots", p), out)
            page.image(out, rel, f"{os.path.basename(os.path.abspath(folder))}: {p}")
    page.write(out, title)
    return True


def main(argv):
    if not argv:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        return 2
    if argv[0] == "--study":
        if len(argv) < 3:
            print("usage: report.py --study OUT DIR [DIR ...]", file=sys.stderr)
            return 2
        if study_report(argv[1], argv[2:]):
            print(f"report: {os.path.join(argv[1], 'report.html')} and report.md")
            return 0
        print("report: no slope run among " + " ".join(argv[2:]), file=sys.stderr)
        return 2
    status = 0
    for folder in argv:
        if sweep_report(folder) or run_report(folder):
            print(f"report: {os.path.join(folder, 'report.html')} and report.md")
        else:
            print(f"report: {folder} has neither sweep.csv nor summary.json", file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
