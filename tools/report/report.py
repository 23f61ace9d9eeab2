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
PAPER_LAB = {  # Table 3: target (actual rock) and the paper's numerical value
    "young_modulus": ("E", 2.4e9, 2.44e9, 1e-9, "GPa"),
    "poisson_ratio": ("ν", 0.16, 0.163, 1.0, ""),
    "ucs": ("UCS", 5.6e6, 5.604e6, 1e-6, "MPa"),
    "tensile_strength": ("σt (Brazilian)", 1.4e6, 1.432e6, 1e-6, "MPa"),
}
PLOTS = ["slope.png", "slope_gauges.png", "slope_stages.png", "stress_strain.png", "specimen.png", "heap.png",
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
    page.heading("Against the paper and the centrifuge test")
    rows = []
    for key, label in (("collapse_g", "collapse load"), ("failure_surface_angle_deg", "failure surface to the joints' normal"),
                       ("failure_mode", "failure mode")):
        ours = s.get(key)
        pd, pv, td, tv = PAPER_SLOPE[key]
        if key == "failure_mode":
            rows.append([label, fmt(ours), pd, td, "same" if ours == pv else "differs", "same" if ours == tv else "differs"])
        else:
            unit = " g" if key == "collapse_g" else "°"
            rows.append([label, fmt(ours) + (unit if ours is not None else ""), pd, td, differ(ours, pv), differ(ours, tv)])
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
        ["stages; loading cycles", f"{fmt(s.get('stages'))}; {fmt(s.get('loading_cycles'))}"],
        ["first crack", f"stage {fmt(s.get('first_crack_stage'))} ({fmt(s.get('first_crack_g'))} g)"],
        ["cracks: tension, shear; rock, joints",
         f"{fmt(s.get('cracks_tension'))}, {fmt(s.get('cracks_shear'))}; {fmt(s.get('cracks_matrix'))}, {fmt(s.get('cracks_joint'))}"],
        ["displacement of A, B at the end", f"{fmt(1e3 * s['displacement_A'] if isinstance(s.get('displacement_A'), float) else None)} mm, "
                                            f"{fmt(1e3 * s['displacement_B'] if isinstance(s.get('displacement_B'), float) else None)} mm"],
        ["failure surface: Theil-Sen; r²; columns used / toppled / all",
         f"{fmt(fs.get('robust_angle_deg'))}°; {fmt(fs.get('r_squared'))}; {fmt(fs.get('columns_used'))} / "
         f"{fmt(fs.get('columns_toppled'))} / {fmt(fs.get('columns_total'))}"],
        ["failure surface: height at the toe above the toe; ends on",
         f"{fmt(1e3 * (fs['z_at_toe'] - sl['z_base']) if isinstance(fs.get('z_at_toe'), float) and 'z_base' in sl else None)} mm; "
         f"{fmt(fs.get('ends_on'))}"],
        ["wall time (this session), threads", f"{fmt(s.get('wall_seconds'))} s, {fmt(s.get('threads'))}"],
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
        values = ", ".join(f"{k} = {v}" for k, v in g.get("values", {}).items()) or "(the case)"
        c, a = g.get("collapse_g", {}), g.get("failure_surface_angle_deg", {})
        modes = ", ".join(f"{k} {v}" for k, v in g.get("failure_modes", {}).items())
        grows.append([values, f"{fmt(c.get('mean'))} ± {fmt(c.get('sd'))} ({fmt(c.get('count'))})",
                      f"{fmt(a.get('mean'))} ± {fmt(a.get('sd'))} ({fmt(a.get('count'))})", modes or "–"])
    page.table(["values", "collapse g", "failure surface [deg]", "modes"], grows)
    page.para("The seed's PFC3D model: collapse at 92 g, failure surface 12.95°, flexural; the centrifuge test: "
              "80-85 g, 12-20°.")
    page.heading("Points")
    if rows:
        page.table(rows[0], rows[1:])
    page.write(folder, title)
    return True


def main(argv):
    if not argv:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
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
