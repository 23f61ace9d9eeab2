#!/usr/bin/env python3
"""Plots of one Topple run: plot_run.py RUN_DIR [--color auto|speed|band]

Reads RUN_DIR/series.csv (columns step, time, then named columns) and the other files named below, and
writes into RUN_DIR/plots/:
  energies.png     stored energies, cumulated work and dissipation, and the energy residual vs time
  unbalanced.png   unbalanced force ratio vs time (log scale)
  walls.png        wall forces wall.<name>.fx/fy/fz vs time (walls whose force is always 0 left out)
  contacts.png     contacts per particle vs time
  particles.png    side view (x-z) of RUN_DIR/particles.csv, balls to scale, if that file exists
  cracks.png       cumulative crack counts (tension, shear, total) vs step, when series.csv counts a crack
  stress_strain.png  lab tests: stress vs axial strain (UCS: and vs lateral strain, drawn on the negative
                   side) from RUN_DIR/stress_strain.csv, crack counts on a twin axis, E, nu and the peak
                   from RUN_DIR/summary.json
  specimen.png     runs with RUN_DIR/cracks.csv: two side views (x-z, y-z) of the final balls with the
                   cracks drawn as segments (red tension, blue shear)
  heap.png         runs with [repose]: the heap's surface profile (RUN_DIR/heap_profile.csv), the fitted
                   line and the angle of repose from RUN_DIR/summary.json, over a side view of the heap
  direct_shear.png direct shear tests (RUN_DIR/direct_shear.csv): shear stress against shear displacement for each
                   normal stress, and the peaks and residuals against the normal stress with the Mohr-Coulomb
                   lines of RUN_DIR/summary.json
  slope_gauges.png slope runs (RUN_DIR/stages.csv): horizontal displacement of gauges A and B (and the
                   face row, light) against the gravity level, at the end of each stage (seed Figure 7)
  slope_stages.png slope runs: cracks by mode and site, and the energies, against the gravity level
  slope.png        slope runs: the slope in x-z at 1 g, at the end of the last finished stage (before the
                   collapse; RUN_DIR/stage_last.csv) and at the end, coloured by horizontal displacement,
                   cracks drawn by mode (seed Figures 8 and 9), the fitted failure surface over the last

A plot whose file or columns are missing is skipped without a word; a plot that fails is reported on stderr and
the others are still made: the exit status is 0 unless the command line is wrong.
Needs only numpy and matplotlib (Debian's python3-matplotlib; run with /usr/bin/python3 elsewhere).
"""
import argparse
import csv
import math
import os
import re
import sys

STORED = [("e_kinetic", "kinetic (translation)"), ("e_kinetic_rotation", "kinetic (rotation)"),
          ("e_strain", "strain")]
WORK = [("e_body_work", "body work (gravity)"), ("e_wall_work", "wall work")]
DISSIPATED = [("e_local_damping", "local damping"), ("e_slip", "friction slip"), ("e_dashpot", "dashpot")]
# Bonded-particle, smooth-joint and fluid terms: drawn only when the column is there and not all zero.
STORED_BONDED = [("e_bond_strain", "bond strain"), ("e_joint_strain", "joint strain")]
WORK_BONDED = [("e_dilation", "joint dilation work"), ("e_fluid_work", "fluid work")]
DISSIPATED_BONDED = [("e_breakage", "bond/joint breakage"), ("e_rolling", "rolling resistance")]
WALL_COLUMN = re.compile(r"^wall\.(.+)\.(fx|fy|fz)$")


def warn(message):
    print(f"plot_run.py: warning: {message}", file=sys.stderr)


def read_csv(path, text=()):
    """The columns of a CSV file with a header line, as {name: numpy float array} in file order.
    Cells that are not numbers become NaN; short rows are padded with NaN. The columns named in text are
    kept as numpy arrays of stripped strings instead (a missing cell: "")."""
    import numpy as np
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            return {}
        rows = []
        words = {name: [] for name in text if name in header}
        for row in reader:
            if not row or all(not c.strip() for c in row):
                continue
            values = []
            for k in range(len(header)):
                try:
                    values.append(float(row[k]))
                except (IndexError, ValueError):
                    values.append(math.nan)
            rows.append(values)
            for name in words:
                k = header.index(name)
                words[name].append(row[k].strip() if k < len(row) else "")
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    columns = {name: data[:, k] for k, name in enumerate(header)}
    for name, cells in words.items():
        columns[name] = np.array(cells, dtype=str)
    return columns


def nonzero(columns, name):
    """Whether the column is there and holds a finite value other than 0."""
    import numpy as np
    if name not in columns:
        return False
    v = columns[name]
    return bool(np.any(np.isfinite(v) & (v != 0)))


def save(fig, path):
    """Saves to a temporary name and renames it into place, so a reader never sees a torn file."""
    import matplotlib.pyplot as plt
    tmp = path + ".tmp"
    try:
        fig.savefig(tmp, format="png", dpi=120)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def time_axis(series):
    if "time" in series:
        return series["time"], "time [s]"
    if "step" in series:
        return series["step"], "step"
    return None, None


def plot_energies(series, out):
    import matplotlib.pyplot as plt
    t, xlabel = time_axis(series)
    stored = [(c, label) for c, label in STORED if c in series]
    stored += [(c, label) for c, label in STORED_BONDED if nonzero(series, c)]
    work = [(c, label) for c, label in WORK if c in series]
    work += [(c, label) for c, label in WORK_BONDED if nonzero(series, c)]
    spent = work + [(c, label) for c, label in DISSIPATED if c in series]
    spent += [(c, label) for c, label in DISSIPATED_BONDED if nonzero(series, c)]
    residual = "e_residual" in series
    panels = [p for p in (stored, spent, [("e_residual", "residual")] if residual else []) if p]
    if t is None or not panels:
        return False
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(9, 2.8 * len(panels) + 0.6), squeeze=False)
    axes = axes[:, 0]
    k = 0
    if stored:
        ax = axes[k]
        k += 1
        total = None
        for c, label in stored:
            ax.plot(t, series[c], label=label)
            total = series[c].copy() if total is None else total + series[c]
        if len(stored) > 1:
            ax.plot(t, total, "k--", lw=1, label="stored total")
        ax.set_ylabel("stored energy [J]")
        ax.set_title("Stored energies")
        ax.legend(loc="best", fontsize="small")
    if spent:
        ax = axes[k]
        k += 1
        for c, label in spent:
            style = "-" if c in dict(work) else "--"
            ax.plot(t, series[c], style, label=label)
        ax.set_ylabel("cumulated [J]")
        ax.set_title("Work done on the balls (solid) and energy dissipated (dashed), since step 0")
        ax.legend(loc="best", fontsize="small")
    if residual:
        ax = axes[k]
        r = series["e_residual"]
        ax.plot(t, r, color="tab:red")
        ax.axhline(0, color="k", lw=0.5)
        finite = r[~(r != r)]
        worst = float(abs(finite).max()) if finite.size else math.nan
        ax.set_ylabel("residual [J]")
        ax.set_title(f"Energy residual: stored + dissipated - (initial + work)   (max |residual| {worst:.3g} J)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(xlabel)
    fig.tight_layout()
    save(fig, os.path.join(out, "energies.png"))
    return True


def plot_curve(series, out, column, ylabel, title, filename, log=False):
    """One series column against time (log scale: only its positive values)."""
    import matplotlib.pyplot as plt
    import numpy as np
    t, xlabel = time_axis(series)
    if t is None or column not in series:
        return False
    y = series[column]
    keep = np.isfinite(y) & (y > 0) if log else np.isfinite(y)
    if not keep.any():
        return False
    fig, ax = plt.subplots(figsize=(9, 4))
    (ax.semilogy if log else ax.plot)(t[keep], y[keep])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save(fig, os.path.join(out, filename))
    return True


def plot_unbalanced(series, out):
    return plot_curve(series, out, "unbalanced_ratio", "mean unbalanced force / mean contact force",
                      "Unbalanced force ratio", "unbalanced.png", log=True)


def plot_walls(series, out):
    import matplotlib.pyplot as plt
    import numpy as np
    t, xlabel = time_axis(series)
    if t is None:
        return False
    walls = {}  # name -> {component: column}, in column order
    for column in series:
        m = WALL_COLUMN.match(column)
        if m:
            walls.setdefault(m.group(1), {})[m.group(2)] = column
    loaded = {}
    for name, parts in walls.items():
        values = [series[c] for c in parts.values()]
        if any(np.any(np.isfinite(v) & (v != 0)) for v in values):
            loaded[name] = parts
    if not loaded:
        return False
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    colors = {name: f"C{k % 10}" for k, name in enumerate(loaded)}  # one colour per wall in every panel
    for ax, comp in zip(axes, ("fx", "fy", "fz")):
        for name, parts in loaded.items():
            if comp in parts:
                ax.plot(t, series[parts[comp]], color=colors[name])
        ax.set_ylabel(f"{comp} [N]")
        ax.grid(True, alpha=0.3)
    handles = [plt.Line2D([], [], color=colors[name], label=name) for name in loaded]
    axes[0].legend(handles=handles, loc="best", fontsize="small", ncol=2)
    axes[0].set_title("Force of the balls on the walls")
    axes[-1].set_xlabel(xlabel)
    fig.tight_layout()
    save(fig, os.path.join(out, "walls.png"))
    return True


def plot_contacts(series, out):
    return plot_curve(series, out, "contacts_per_particle", "contacts per particle", "Coordination number",
                      "contacts.png")


def plot_particles(path, out, color):
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import EllipseCollection
    balls = read_csv(path)
    if not all(c in balls for c in ("x", "z", "radius")) or balls["x"].size == 0:
        return False
    # rows that cannot be drawn (a position or radius that is not a number, a radius <= 0) are left out
    ok = np.isfinite(balls["x"]) & np.isfinite(balls["z"]) & np.isfinite(balls["radius"]) & (balls["radius"] > 0)
    if not ok.any():
        return False
    balls = {c: v[ok] for c, v in balls.items()}
    x, z, r = balls["x"], balls["z"], balls["radius"]
    n = x.size
    y = balls.get("y", np.zeros(n))
    has_speed = all(c in balls for c in ("vx", "vy", "vz"))
    ids = balls.get("id", np.arange(n, dtype=float))
    if color == "auto":
        color = "band" if n >= 200 or not has_speed else "speed"
    if color == "speed" and not has_speed:
        color = "band"

    # seen from -y: the balls nearest the viewer (smallest y) are drawn last
    order = np.argsort(-y, kind="stable")
    if color == "speed":
        values = np.sqrt(balls["vx"] ** 2 + balls["vy"] ** 2 + balls["vz"] ** 2)
        cmap, label = "viridis", "speed [m/s]"
    else:
        bands = 10
        rank = np.empty(n)
        rank[np.argsort(ids, kind="stable")] = np.arange(n)
        values = np.floor(rank * bands / n)
        cmap, label = "tab10", f"id band ({bands} bands of equal count, by id)"

    lo_x, hi_x = float(np.min(x - r)), float(np.max(x + r))
    lo_z, hi_z = float(np.min(z - r)), float(np.max(z + r))
    span_x, span_z = max(hi_x - lo_x, 1e-12), max(hi_z - lo_z, 1e-12)
    width = 9.0
    height = min(max(width * span_z / span_x, 3.0), 12.0)
    fig, ax = plt.subplots(figsize=(width + 1.5, height + 1.0))
    d = 2 * r[order]
    coll = EllipseCollection(d, d, np.zeros(n), units="xy", offsets=np.column_stack([x[order], z[order]]),
                             transOffset=ax.transData, cmap=cmap, edgecolors="k",
                             linewidths=0.2 if n > 2000 else 0.5)
    coll.set_array(values[order])
    if color == "band":
        coll.set_clim(-0.5, 9.5)
    ax.add_collection(coll)
    pad_x, pad_z = 0.02 * span_x, 0.02 * span_z
    ax.set_xlim(lo_x - pad_x, hi_x + pad_x)
    ax.set_ylim(lo_z - pad_z, hi_z + pad_z)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"Side view (x-z, seen from -y), {n} balls to scale")
    fig.colorbar(coll, ax=ax, label=label, shrink=0.8)
    fig.tight_layout()
    save(fig, os.path.join(out, "particles.png"))
    return True


def read_summary(run):
    """RUN_DIR/summary.json as a dict; {} when it is missing or unreadable."""
    import json
    try:
        with open(os.path.join(run, "summary.json")) as f:
            j = json.load(f)
        return j if isinstance(j, dict) else {}
    except Exception:
        return {}


def case_name(run, summary):
    name = summary.get("case")
    if isinstance(name, str) and name:
        return name
    return os.path.basename(os.path.normpath(run)) or run


def number(d, key):
    """d[key] as a finite float, else None."""
    try:
        v = float(d.get(key))
    except (TypeError, ValueError, AttributeError):
        return None
    return v if math.isfinite(v) else None


CRACK_COLORS = {"tension": "tab:red", "shear": "tab:blue", "total": "k"}


def plot_cracks(series, out, case):
    """Cumulative crack counts vs step: tension, shear, their total (and the joint-site share if any)."""
    import matplotlib.pyplot as plt
    import numpy as np
    if "step" not in series or not ("cracks_tension" in series and "cracks_shear" in series):
        return False
    tension, shear = series["cracks_tension"], series["cracks_shear"]
    total = tension + shear
    if not np.any(np.isfinite(total) & (total > 0)):
        return False
    step = series["step"]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(step, total, color=CRACK_COLORS["total"], lw=1.8, label=f"total ({final_count(total)})")
    ax.plot(step, tension, color=CRACK_COLORS["tension"], label=f"tension ({final_count(tension)})")
    ax.plot(step, shear, color=CRACK_COLORS["shear"], label=f"shear ({final_count(shear)})")
    if nonzero(series, "cracks_joint"):
        ax.plot(step, series["cracks_joint"], ":", color="tab:purple",
                label=f"of which at joints ({final_count(series['cracks_joint'])})")
    ax.set_xlabel("step")
    ax.set_ylabel("cracks (cumulative count)")
    ax.set_title(f"Cracks (broken bonds and bonded joints) of case '{case}'")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")
    fig.tight_layout()
    save(fig, os.path.join(out, "cracks.png"))
    return True


def final_count(v):
    import numpy as np
    finite = v[np.isfinite(v)]
    return int(finite[-1]) if finite.size else 0


def plot_stress_strain(path, out, summary, case):
    """Lab test curve: stress [MPa] vs axial strain (right) and, for UCS, vs lateral strain drawn on the
    negative side (left); crack counts on a twin axis; E, nu and the peak from summary.json."""
    import matplotlib.pyplot as plt
    import numpy as np
    curve = read_csv(path)
    if not all(c in curve for c in ("axial_strain", "stress")):
        return False
    ok = np.isfinite(curve["axial_strain"]) & np.isfinite(curve["stress"])
    if not ok.any():
        return False
    curve = {c: v[ok] for c, v in curve.items()}
    axial = 100 * curve["axial_strain"]  # [%]
    stress = curve["stress"] / 1e6  # [MPa]
    specimen = summary.get("specimen") if isinstance(summary.get("specimen"), dict) else {}
    test = specimen.get("test")
    lateral = None
    if "lateral_strain" in curve and nonzero(curve, "lateral_strain") and test != "brazilian":
        # drawn on the negative side: the file has extension positive (UCS), contraction positive (tension)
        lateral = -100 * curve["lateral_strain"]
    if test not in ("ucs", "brazilian", "tension"):
        test = "ucs" if lateral is not None or "ucs" in summary else ("brazilian" if "tensile_strength" in summary
                                                                       else None)

    fig, ax = plt.subplots(figsize=(10, 7.2))
    handles = []
    handles += ax.plot(axial, stress, color="k", lw=1.8, label="stress vs axial strain")
    if lateral is not None:
        handles += ax.plot(lateral, stress, color="tab:green", lw=1.8,
                           label="stress vs lateral strain (" + ("contraction" if test == "tension" else "extension") +
                           ", drawn negative)")
        ax.axvline(0, color="k", lw=0.6)
    if test == "ucs" and "gauge_axial_strain" in curve and nonzero(curve, "gauge_axial_strain"):
        handles += ax.plot(100 * curve["gauge_axial_strain"], stress, color="0.45", lw=1.2, ls="--",
                           label="stress vs gauge axial strain (middle half of the height)")
        if "gauge_lateral_strain" in curve and nonzero(curve, "gauge_lateral_strain"):
            handles += ax.plot(-100 * curve["gauge_lateral_strain"], stress, color="tab:green", lw=1.2, ls="--",
                               label="stress vs gauge lateral strain (drawn negative)")
    peak = int(np.argmax(stress))
    handles += ax.plot([axial[peak]], [stress[peak]], "o", color="tab:orange", ms=7, zorder=5,
                       label=f"peak {stress[peak]:.3g} MPa at axial strain {axial[peak]:.3g} %")

    young = number(summary, "young_modulus")
    if young is not None and young > 0:
        # the secant from the first sample to the point where the curve reaches half the peak
        peak_stress = number(summary, "tensile_strength" if test == "tension" else "ucs")
        peak_stress = peak_stress if peak_stress is not None else float(curve["stress"][peak])
        # UCS: the secant is the gauge's (summary.json moduli_from), drawn on the gauge's curve
        gauge = summary.get("moduli_from") == "gauge" and "gauge_axial_strain" in curve
        s0, e0 = float(curve["stress"][0]), float(curve["gauge_axial_strain" if gauge else "axial_strain"][0])
        half = 0.5 * peak_stress
        e_half = e0 + (half - s0) / young
        handles += ax.plot([100 * e0, 100 * e_half], [s0 / 1e6, half / 1e6], "--", color="tab:orange", lw=2,
                           label=f"secant modulus E = {young / 1e9:.3g} GPa ({'gauge, ' if gauge else ''}first "
                                 f"sample to 50 % of the peak)")
        ax.plot([100 * e_half], [half / 1e6], "s", color="tab:orange", ms=5)

    # the crack counts on a twin axis, against the axial strain
    if "cracks_tension" in curve and "cracks_shear" in curve:
        tension, shear = curve["cracks_tension"], curve["cracks_shear"]
        total = curve["cracks"] if "cracks" in curve else tension + shear
        if np.any(np.isfinite(total) & (total > 0)):
            ax2 = ax.twinx()
            for values, key, label in ((total, "total", "total"), (tension, "tension", "tension"),
                                       (shear, "shear", "shear")):
                handles += ax2.plot(axial, values, drawstyle="steps-post", color=CRACK_COLORS[key], lw=1,
                                    alpha=0.7, ls=":" if key == "total" else "-",
                                    label=f"cracks, {label} ({final_count(values)})")
            ax2.set_ylabel("cracks (cumulative count)")
            ax2.set_ylim(bottom=0)
            ax.set_zorder(ax2.get_zorder() + 1)  # the stress curves above the crack counts
            ax.patch.set_visible(False)

    if test == "brazilian":
        ax.set_ylabel("indirect tensile stress 2F / (pi D t) [MPa]")
        ax.set_xlabel("axial strain: platen gap shortening / initial gap [%]")
    elif test == "tension":
        ax.set_ylabel("tensile stress F / A [MPa]")
        ax.set_xlabel("strain of the free balls [%]   (lateral contraction < 0 < axial extension)")
    else:
        ax.set_ylabel("axial stress F / A [MPa]")
        ax.set_xlabel("strain [%]   (lateral < 0 < axial)" if lateral is not None else "axial strain [%]")
    ax.set_ylim(bottom=min(0.0, float(np.min(stress))))
    ax.grid(True, alpha=0.3)

    # the results, in a box
    lines = []
    if test in ("brazilian", "tension"):
        sigma_t = number(summary, "tensile_strength")
        if sigma_t is not None:
            kind = "direct" if test == "tension" else "Brazilian"
            lines.append(f"{kind} tensile strength = {sigma_t / 1e6:.3g} MPa")
    if test == "tension":
        if young is not None:
            lines.append(f"E (tension) = {young / 1e9:.3g} GPa")
        nu = number(summary, "poisson_ratio")
        if nu is not None:
            lines.append(f"nu (tension) = {nu:.3g}")
    elif test != "brazilian":
        ucs = number(summary, "ucs")
        if ucs is not None:
            lines.append(f"UCS = {ucs / 1e6:.3g} MPa")
        if young is not None:
            lines.append(f"E = {young / 1e9:.3g} GPa")
        nu = number(summary, "poisson_ratio")
        if nu is not None:
            lines.append(f"nu = {nu:.3g}")
        young_platens, nu_platens = number(summary, "young_modulus_platens"), number(summary, "poisson_ratio_platens")
        if young_platens and nu_platens is not None:
            lines[-2:] = [f"E = {young / 1e9:.3g} GPa, nu = {nu:.3g} (gauge: the middle half)",
                          f"platens: E = {young_platens / 1e9:.3g} GPa, nu = {nu_platens:.3g}"]
    eps_peak = number(summary, "peak_axial_strain")
    if eps_peak is not None:
        lines.append(f"axial strain at peak = {100 * eps_peak:.3g} %")
    if lines:
        ax.text(0.02, 0.97, "\n".join(lines), transform=ax.transAxes, va="top", ha="left", fontsize="medium",
                bbox=dict(boxstyle="round", facecolor="white", alpha=0.85, edgecolor="0.6"), zorder=10)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize="small",
              frameon=False)

    label = {"ucs": "UCS test", "brazilian": "Brazilian test", "tension": "Direct tension test"}.get(test, "Lab test")
    width, height = number(specimen, "width"), number(specimen, "height")
    shape = specimen.get("shape")
    size = ""
    if width is not None and height is not None:
        if test == "brazilian":
            size = f": disc D = {1000 * width:.3g} mm, t = {1000 * height:.3g} mm"
        else:
            size = f": {shape or 'specimen'} {1000 * width:.3g} mm wide, {1000 * height:.3g} mm high"
    ax.set_title(f"{label} of case '{case}'{size}")
    fig.tight_layout()
    save(fig, os.path.join(out, "stress_strain.png"))
    return True


def read_vtp_arrays(path, names):
    """Named point arrays of a Topple particle snapshot (.vtp, appended raw, UInt64 headers, little
    endian) as {name: numpy array of shape (n, components)}, plus "Step" when the file gives it.
    None when the file is not in that form."""
    import numpy as np
    with open(path, "rb") as f:
        raw = f.read()
    mark = raw.find(b'<AppendedData encoding="raw">')
    if mark < 0:
        return None
    head = raw[:mark].decode("latin-1")
    if 'header_type="UInt64"' not in head or 'byte_order="LittleEndian"' not in head:
        return None
    start = raw.find(b"_", mark) + 1
    if start <= 0:
        return None
    types = {"Float64": "<f8", "Int64": "<i8", "Int32": "<i4", "Float32": "<f4", "UInt8": "u1"}
    arrays = {}
    for tag in re.findall(r"<DataArray\b[^>]*>", head):
        attrs = dict(re.findall(r'(\w+)="([^"]*)"', tag))
        name = attrs.get("Name")
        if name not in names or attrs.get("format") != "appended" or attrs.get("type") not in types:
            continue
        at = start + int(attrs["offset"])
        size = int(np.frombuffer(raw, dtype="<u8", count=1, offset=at)[0])
        values = np.frombuffer(raw, dtype=types[attrs["type"]], count=size // np.dtype(types[attrs["type"]]).itemsize,
                               offset=at + 8)
        arrays[name] = values.reshape(-1, int(attrs.get("NumberOfComponents", "1")))
    m = re.search(r'Name="Step"[^>]*format="ascii">\s*(-?\d+)', head)
    if m:
        arrays["Step"] = int(m.group(1))
    return arrays


def final_displacement(run, balls):
    """|displacement| [m] of the balls of particles.csv (in its row order) from the last particle
    snapshot, when that snapshot holds the same balls at the same places (the final state); else None."""
    import numpy as np
    folder = os.path.join(run, "snapshots")
    try:
        snaps = sorted(f for f in os.listdir(folder) if re.fullmatch(r"particles_\d+\.vtp", f))
    except OSError:
        return None
    if not snaps or "id" not in balls:
        return None
    try:
        a = read_vtp_arrays(os.path.join(folder, snaps[-1]), {"id", "displacement", "Points"})
    except (OSError, ValueError, KeyError, IndexError):  # a torn or foreign file: no colours
        return None
    if not a or not all(k in a for k in ("id", "displacement", "Points")):
        return None
    ids = a["id"][:, 0]
    if ids.size != balls["id"].size or a["displacement"].shape != (ids.size, 3) or a["Points"].shape != (ids.size, 3):
        return None
    order = np.argsort(ids, kind="stable")
    where = np.searchsorted(ids[order], balls["id"])
    where = np.clip(where, 0, ids.size - 1)
    rows = order[where]
    if not np.array_equal(ids[rows], balls["id"]):
        return None
    points = a["Points"][rows]
    here = np.column_stack([balls["x"], balls["y"], balls["z"]])
    scale = max(float(np.max(balls["radius"])), 1e-300)
    if not np.all(np.abs(points - here) <= 1e-9 * scale + 1e-12 * np.abs(here)):
        return None  # the snapshot is of another state than particles.csv
    return np.linalg.norm(a["displacement"][rows], axis=1)


def crack_segments(cracks, keep, a, b):
    """Segments [(p, q)] in the view plane of axes a, b (0 x, 1 y, 2 z): through each crack's centre,
    perpendicular to its normal projected onto the plane, of half-length the crack's radius."""
    import numpy as np
    pos = [cracks[c][keep] for c in ("x", "y", "z")]
    nrm = [cracks[c][keep] for c in ("nx", "ny", "nz")]
    r = cracks["radius"][keep]
    na, nb = nrm[a], nrm[b]
    length = np.hypot(na, nb)
    flat = length < 1e-9  # a crack seen face on: no direction in this plane, drawn along the first axis
    da = np.where(flat, 1.0, -nb / np.where(flat, 1.0, length))
    db = np.where(flat, 0.0, na / np.where(flat, 1.0, length))
    p = np.column_stack([pos[a] - r * da, pos[b] - r * db])
    q = np.column_stack([pos[a] + r * da, pos[b] + r * db])
    return np.stack([p, q], axis=1)


def plot_specimen(run, out, summary, case):
    """The broken specimen: side views x-z and y-z of the final balls, the cracks over them."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.colors import LinearSegmentedColormap
    balls = read_csv(os.path.join(run, "particles.csv"))
    cracks = read_csv(os.path.join(run, "cracks.csv"), text=("mode", "site"))
    if not all(c in balls for c in ("x", "y", "z", "radius")) or balls["x"].size == 0:
        return False
    needed = ("x", "y", "z", "nx", "ny", "nz", "radius", "mode")
    if not all(c in cracks for c in needed):
        return False
    ok = np.isfinite(balls["radius"]) & (balls["radius"] > 0)
    for c in ("x", "y", "z"):
        ok &= np.isfinite(balls[c])
    if not ok.any():
        return False
    balls = {c: v[ok] for c, v in balls.items()}
    n = balls["x"].size
    good = np.isfinite(cracks["radius"]) & (cracks["radius"] > 0)
    for c in ("x", "y", "z", "nx", "ny", "nz"):
        good &= np.isfinite(cracks[c])
    mode = cracks["mode"]
    site = cracks["site"] if "site" in cracks else np.full(mode.size, "", dtype=str)
    tension, shear = good & (mode == "tension"), good & (mode == "shear")

    disp = None
    try:
        disp = final_displacement(run, balls)
    except Exception:
        disp = None

    lo = [float(np.min(balls[c] - balls["radius"])) for c in ("x", "y", "z")]
    hi = [float(np.max(balls[c] + balls["radius"])) for c in ("x", "y", "z")]
    span = [max(h - l, 1e-12) for l, h in zip(lo, hi)]
    views = [(0, 2, "x-z, seen from -y"), (1, 2, "y-z, seen from +x")]
    names = "xyz"
    width = 11.0
    height = min(max(width * 0.85 * span[2] / (span[0] + span[1]), 3.5), 11.0)
    fig, axes = plt.subplots(1, 2, figsize=(width + (1.2 if disp is not None else 0), height + 1.8),
                             gridspec_kw={"width_ratios": [span[0], span[1]]}, squeeze=False)
    axes = axes[0]
    if disp is not None:
        cmap = LinearSegmentedColormap.from_list("light_greys", ["#f4f4f4", "#8c8c8c"])
        dmm = 1000 * disp
        # the scale up to the 98th percentile: a few balls flung off do not wash out the specimen
        d_lo, d_hi = float(np.min(dmm)), float(np.percentile(dmm, 98))
        d_hi = max(d_hi, d_lo + 1e-12)
        extend = "max" if float(np.max(dmm)) > d_hi else "neither"
    coll = None
    for ax, (a, b, label) in zip(axes, views):
        depth = balls[names[3 - a - b]]
        order = np.argsort(-depth if a == 0 else depth, kind="stable")  # the nearest drawn last
        d = 2 * balls["radius"][order]
        coll = EllipseCollection(d, d, np.zeros(n), units="xy",
                                 offsets=np.column_stack([balls[names[a]][order], balls[names[b]][order]]),
                                 transOffset=ax.transData, edgecolors="0.55", linewidths=0.25 if n > 2000 else 0.4,
                                 facecolors="0.88" if disp is None else None, cmap=cmap if disp is not None else None)
        if disp is not None:
            coll.set_array(dmm[order])
            coll.set_clim(d_lo, d_hi)
        ax.add_collection(coll)
        for keep, color in ((tension, CRACK_COLORS["tension"]), (shear, CRACK_COLORS["shear"])):
            if keep.any():
                ax.add_collection(LineCollection(crack_segments(cracks, keep, a, b), colors=color, linewidths=1.6,
                                                 capstyle="round", zorder=3))
        pad_a, pad_b = 0.03 * span[a], 0.03 * span[b]
        ax.set_xlim(lo[a] - pad_a, hi[a] + pad_a)
        ax.set_ylim(lo[b] - pad_b, hi[b] + pad_b)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{names[a]} [m]")
        ax.set_ylabel(f"{names[b]} [m]")
        ax.set_title(label)
        ax.tick_params(labelsize="small")

    def counted(keep, what):
        joint = int(np.count_nonzero(keep & (site == "joint")))
        return f"{what}: {int(np.count_nonzero(keep))}" + (f" ({joint} at joints)" if joint else "")

    handles = [plt.Line2D([], [], color=CRACK_COLORS["tension"], lw=2, label=counted(tension, "tension")),
               plt.Line2D([], [], color=CRACK_COLORS["shear"], lw=2, label=counted(shear, "shear"))]
    total = int(np.count_nonzero(tension | shear))
    step = summary.get("steps")
    at = f" at step {step}" if isinstance(step, int) else ""
    fig.suptitle(f"Specimen of case '{case}'{at}: {n} balls to scale, {total} cracks\n"
                 "cracks: segments across the crack normal, half-length = crack radius, projected on the view")
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize="medium", frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    if disp is not None:
        fig.colorbar(coll, ax=list(axes), label="ball displacement since step 0 [mm]", shrink=0.8, pad=0.02,
                     extend=extend)
    save(fig, os.path.join(out, "specimen.png"))
    return True


def plot_heap(run, out, summary, case):
    """The heap's surface profile (rho, height above the base) with the fitted line over the fit band, and
    the balls of the heap seen from the side (radial distance from the axis against height)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    profile = read_csv(os.path.join(run, "heap_profile.csv"))
    if not profile or len(profile.get("rho", [])) == 0:
        return False
    fit = summary.get("repose") if isinstance(summary.get("repose"), dict) else {}
    base = number(fit, "base_z") or 0.0
    fig, ax = plt.subplots(figsize=(8, 4.5))
    balls = read_csv(os.path.join(run, "particles.csv"))
    if balls and "fixed" in balls:
        centre = fit.get("centre") or [0.0, 0.0]
        free = (balls["fixed"] == 0) & (balls["z"] > base)
        rho = np.hypot(balls["x"][free] - centre[0], balls["y"][free] - centre[1])
        ax.scatter(1e3 * rho, 1e3 * (balls["z"][free] - base), s=2, c="0.75", label="heap balls (centres)")
    ax.plot(1e3 * profile["rho"], 1e3 * profile["surface_height"], "o-", color="tab:blue", ms=3,
            label="surface profile (top of each radial bin)")
    angle, toe, height = number(fit, "angle_deg"), number(fit, "toe_radius"), number(fit, "height")
    band = fit.get("fit_band") or [0.2, 0.8]
    if angle is not None and toe is not None and height is not None:
        lo, hi = band[0] * height, band[1] * height
        slope = np.tan(np.radians(angle))
        r_lo, r_hi = toe - hi / slope, toe - lo / slope
        ax.plot(1e3 * np.array([r_lo, r_hi]), 1e3 * np.array([hi, lo]), "-", color="tab:red", lw=2,
                label=f"fit over {band[0]:.0%}-{band[1]:.0%} of the height: {angle:.2f} deg")
    ax.set_xlabel("radial distance from the heap axis [mm]")
    ax.set_ylabel("height above the base [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    robust, sd = number(fit, "robust_angle_deg"), number(fit, "sector_sd_deg")
    extra = f" (Theil-Sen {robust:.2f}, sectors sd {sd:.2f})" if robust is not None and sd is not None else ""
    ax.set_title(f"{case}: angle of repose{extra}")
    ax.legend(loc="upper right", fontsize=8)
    save(fig, os.path.join(out, "heap.png"))
    return True


def read_stages(run):
    path = os.path.join(run, "stages.csv")
    if not os.path.exists(path):
        return None
    stages = read_csv(path, text=("status",))
    return stages if stages and stages.get("g") is not None and stages["g"].size > 0 else None


def plot_slope_gauges(run, out, summary, case):
    """Horizontal displacement of A and B against g at each stage's end (seed Figure 7)."""
    import matplotlib.pyplot as plt
    stages = read_stages(run)
    if stages is None or "disp_A" not in stages:
        return False
    fig, ax = plt.subplots(figsize=(8, 5))
    for name in sorted(k for k in stages if k.startswith("disp_face_")):
        ax.plot(stages["g"], 1e3 * stages[name], color="0.8", lw=0.8)
    ax.plot([], [], color="0.8", lw=0.8, label="face gauges 0.1-0.9 H")
    ax.plot(stages["g"], 1e3 * stages["disp_A"], "o-", ms=3, color="tab:red", label="A (crest edge)")
    ax.plot(stages["g"], 1e3 * stages["disp_B"], "s-", ms=3, color="tab:blue", label="B (face, mid-height)")
    collapse = number(summary, "collapse_g")
    if collapse is not None:
        ax.axvline(collapse, color="k", ls="--", lw=1, label=f"collapse {collapse:.0f} g ({summary.get('collapse_rule')})")
    ax.set_xlabel("gravity level [g]")
    ax.set_ylabel("horizontal displacement since 1 g [mm] (+x: out of the slope)")
    ax.set_title(f"{case}: monitoring points against the gravity level (end of each stage)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, os.path.join(out, "slope_gauges.png"))
    return True


def plot_slope_stages(run, out, summary, case):
    """Cracks by mode and site, and energies, against the gravity level."""
    import matplotlib.pyplot as plt
    stages = read_stages(run)
    if stages is None or "cracks" not in stages:
        return False
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    g = stages["g"]
    a.plot(g, stages["cracks"], "k-", lw=1.8, label=f"total ({final_count(stages['cracks'])})")
    for col, color, label in (("cracks_tension", CRACK_COLORS["tension"], "tension"),
                              ("cracks_shear", CRACK_COLORS["shear"], "shear"),
                              ("cracks_matrix", "tab:green", "in the rock (parallel bonds)"),
                              ("cracks_joint", "tab:orange", "on the joints (smooth-joint bonds)")):
        if col in stages:
            a.plot(g, stages[col], color=color, lw=1, label=f"{label} ({final_count(stages[col])})")
    a.set_xlabel("gravity level [g]")
    a.set_ylabel("cracks (cumulative)")
    a.set_title("cracks at the end of each stage")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    for col, label in (("e_kinetic", "kinetic"), ("e_strain", "contact strain"), ("e_bond_strain", "bond strain"),
                       ("e_joint_strain", "joint strain"), ("e_slip", "friction slip"),
                       ("e_local_damping", "local damping"), ("e_breakage", "breakage"),
                       ("e_body_work", "gravity work")):
        if nonzero(stages, col):
            b.plot(g, stages[col], lw=1.2, label=label)
    b.set_yscale("symlog", linthresh=1e-6)
    b.set_xlabel("gravity level [g]")
    b.set_ylabel("energy [J]")
    b.set_title("energies (stored) and cumulated work and dissipation")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    fig.suptitle(f"{case}: the gravity-increase protocol")
    fig.tight_layout()
    save(fig, os.path.join(out, "slope_stages.png"))
    return True


def plot_slope(run, out, summary, case):
    """The slope in x-z at 1 g, before the collapse and at the end (seed Figures 8-9)."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import EllipseCollection, LineCollection
    end = read_csv(os.path.join(run, "particles.csv"))
    if not end or "x" not in end or "id" not in end:
        return False
    disp = None
    folder = os.path.join(run, "snapshots")
    snaps = sorted(f for f in os.listdir(folder) if re.fullmatch(r"particles_\d+\.vtp", f)) if os.path.isdir(folder) else []
    if snaps:
        a = read_vtp_arrays(os.path.join(folder, snaps[-1]), {"id", "displacement"})
        if a and "id" in a and "displacement" in a and a["id"].shape[0] == end["id"].size:
            order = np.argsort(a["id"][:, 0])
            rows = order[np.searchsorted(a["id"][:, 0][order], end["id"])]
            disp = a["displacement"][rows]
    if disp is None:
        return False
    x0, z0 = end["x"] - disp[:, 0], end["z"] - disp[:, 2]
    states = [("at 1 g", x0, z0, None)]
    last = read_csv(os.path.join(run, "stage_last.csv"))
    stages = read_stages(run)
    if last and "id" in last and last["id"].size == end["id"].size:
        order = np.argsort(last["id"])
        rows = order[np.searchsorted(last["id"][order], end["id"])]
        step_last = None
        g_last = None
        if stages is not None:
            fin = stages["status"] == "finished"
            if fin.any():
                step_last, g_last = float(stages["step"][fin][-1]), float(stages["g"][fin][-1])
        label = f"end of the last finished stage ({g_last:.0f} g)" if g_last is not None else "last finished stage"
        states.append((label, last["x"][rows], last["z"][rows], step_last))
    g_final = number(summary, "g_final")
    states.append((f"end ({g_final:.0f} g)" if g_final is not None else "end", end["x"], end["z"], math.inf))
    cracks = read_csv(os.path.join(run, "cracks.csv"), text=("mode", "site"))
    r = end["radius"]
    fig, axes = plt.subplots(len(states), 1, figsize=(9, 3.4 * len(states)), squeeze=False)
    lo_x, hi_x = float(np.min(x0 - r)), float(np.max(x0 + r))
    lo_z, hi_z = float(np.min(z0 - r)), float(np.max(z0 + r))
    hi_x = max(hi_x, float(np.max(end["x"] + r)))
    vmax = max(float(np.percentile(np.abs(1e3 * disp[:, 0]), 98)), 1e-6)
    fs = summary.get("failure_surface") if isinstance(summary.get("failure_surface"), dict) else {}
    coll = None
    for ax, (label, x, z, upto) in zip(axes[:, 0], states):
        dx = 1e3 * (x - x0)
        d = 2 * r
        coll = EllipseCollection(d, d, np.zeros(d.size), units="xy", offsets=np.column_stack([x, z]),
                                 transOffset=ax.transData, cmap="coolwarm", edgecolors="none")
        coll.set_array(dx)
        coll.set_clim(-vmax, vmax)
        ax.add_collection(coll)
        if upto is not None and cracks and "step" in cracks and cracks["step"].size:
            # The joints' bonds first, thin and grey (they break early and everywhere), then the rock's
            # cracks by mode over them.
            joint = cracks["site"] == "joint" if "site" in cracks else np.zeros(cracks["step"].size, dtype=bool)
            keep = joint & (cracks["step"] <= upto)
            if keep.any():
                ax.add_collection(LineCollection(crack_segments(cracks, keep, 0, 2), colors="0.7", linewidths=0.5,
                                                 zorder=2))
            for mode in ("tension", "shear"):
                keep = ~joint & (cracks["mode"] == mode) & (cracks["step"] <= upto)
                if keep.any():
                    ax.add_collection(LineCollection(crack_segments(cracks, keep, 0, 2), colors=CRACK_COLORS[mode],
                                                     linewidths=1.2, zorder=3))
        if upto is not None and math.isinf(upto) and fs.get("ok"):
            # the fitted basal failure surface, drawn from the toe into the slope (in 1 g coordinates)
            slope_info = summary.get("slope", {})
            xs = np.array([0.0, float(slope_info.get("x_toe", hi_x))])
            zs = float(fs.get("z_at_toe", 0)) + math.tan(math.radians(float(fs.get("rise_deg", 0)))) * (xs[1] - xs)
            ax.plot(xs, zs, "k--", lw=1.2, label=f"failure surface {number(fs, 'angle_deg'):.1f} deg to the joints' normal")
            band = summary.get("crack_band") or {}
            if band.get("ok"):
                dip = float((summary.get("failure_surface") or {}).get("rise_deg", 0)) - float(fs.get("angle_deg", 0))
                zb = float(band["z_at_toe"]) + math.tan(math.radians(float(band["angle_deg"]) + dip)) * (xs[1] - xs)
                ax.plot(xs, zb, "m:", lw=1.5, label=f"crack band {float(band['angle_deg']):.1f} deg (the rock's cracks at collapse)")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(lo_z, hi_z + 0.05 * (hi_z - lo_z))
        ax.set_aspect("equal")
        ax.set_title(label, fontsize=10)
        ax.set_ylabel("z [m]")
    axes[-1, 0].set_xlabel("x [m]")
    fig.colorbar(coll, ax=list(axes[:, 0]), label="horizontal displacement since 1 g [mm]", shrink=0.8, extend="both")
    fig.suptitle(f"{case}: the slope (cracks in the rock: red tension, blue shear; joint bonds broken: grey)")
    save(fig, os.path.join(out, "slope.png"))
    return True


def read_vti_cells(path):
    """A Topple .vti (ImageData, appended raw, UInt64 headers, Float64 cell arrays): (cells (nx, ny, nz), origin,
    spacing, {name: array of shape (nz, ny, nx) or (nz, ny, nx, 3)})."""
    import numpy as np
    data = open(path, "rb").read()
    start = data.index(b"<AppendedData")
    header = data[:start].decode()
    raw = data[data.index(b"_", start) + 1:]
    m = re.search(r'WholeExtent="0 (\d+) 0 (\d+) 0 (\d+)" Origin="([^"]+)" Spacing="([^"]+)"', header)
    nx, ny, nz = (int(m.group(k)) for k in (1, 2, 3))
    origin = [float(v) for v in m.group(4).split()]
    spacing = [float(v) for v in m.group(5).split()]
    arrays = {}
    for a in re.finditer(r'Name="(\w+)"(?: NumberOfComponents="(\d)")? format="appended" offset="(\d+)"', header):
        name, comps, offset = a.group(1), int(a.group(2) or 1), int(a.group(3))
        count = int(np.frombuffer(raw[offset:offset + 8], dtype="<u8")[0])
        values = np.frombuffer(raw[offset + 8:offset + 8 + count], dtype="<f8")
        arrays[name] = values.reshape((nz, ny, nx, comps)) if comps > 1 else values.reshape((nz, ny, nx))
    return (nx, ny, nz), origin, spacing, arrays


def plot_fluid(run, out, summary, case):
    """The fluid of the last snapshot in the x-z plane through the middle of y: the void fraction, the dynamic
    pressure and the velocity (arrows)."""
    import glob
    import matplotlib.pyplot as plt
    import numpy as np
    files = sorted(glob.glob(os.path.join(run, "snapshots", "fluid_*.vti")))
    if not files:
        return False
    (nx, ny, nz), origin, spacing, a = read_vti_cells(files[-1])
    j = ny // 2
    extent = [1e3 * origin[0], 1e3 * (origin[0] + nx * spacing[0]), 1e3 * origin[2], 1e3 * (origin[2] + nz * spacing[2])]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    im = axes[0].imshow(a["void_fraction"][:, j, :], origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=1,
                        aspect="auto")
    fig.colorbar(im, ax=axes[0], label="void fraction")
    axes[0].set_title("void fraction")
    im = axes[1].imshow(a["dynamic_pressure"][:, j, :], origin="lower", extent=extent, cmap="coolwarm", aspect="auto")
    fig.colorbar(im, ax=axes[1], label="dynamic pressure p_d [Pa]")
    xc = 1e3 * (origin[0] + (np.arange(nx) + 0.5) * spacing[0])
    zc = 1e3 * (origin[2] + (np.arange(nz) + 0.5) * spacing[2])
    u = a["velocity"][:, j, :, :]
    axes[1].quiver(xc, zc, u[:, :, 0], u[:, :, 2], color="k", scale_units="xy", angles="xy")
    axes[1].set_title("dynamic pressure, interstitial velocity")
    for ax in axes:
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
    fig.suptitle(f"{case}: fluid at the last snapshot (y cell {j} of {ny})")
    save(fig, os.path.join(out, "fluid.png"))
    return True


def plot_flow(run, out, summary, case):
    """A submerged slope under a flow (issue 14's picture of the flow): the developed flow around the frozen slope at
    the first snapshot (step 0, before the loading), its speed with the velocity's direction, and the dynamic
    pressure, with the slope's outline drawn over both."""
    import glob
    import matplotlib.pyplot as plt
    import numpy as np
    flow = (summary or {}).get("flow")
    if not isinstance(flow, dict) or not flow.get("inflow"):
        return False
    files = sorted(glob.glob(os.path.join(run, "snapshots", "fluid_*.vti")))
    if not files:
        return False
    (nx, ny, nz), origin, spacing, a = read_vti_cells(files[0])
    j = ny // 2
    extent = [origin[0], origin[0] + nx * spacing[0], origin[2], origin[2] + nz * spacing[2]]
    xc = origin[0] + (np.arange(nx) + 0.5) * spacing[0]
    zc = origin[2] + (np.arange(nz) + 0.5) * spacing[2]
    u = a["velocity"][:, j, :, :]
    eps = a["void_fraction"][:, j, :]
    # superficial velocity eps u: what crosses a face per unit area (inside the rock the interstitial u is larger)
    sx, sz = eps * u[:, :, 0], eps * u[:, :, 2]
    speed = np.hypot(sx, sz)
    sl = summary.get("slope", {})
    outline = None
    if all(k in sl for k in ("x_crest", "x_toe", "x_front", "z_base", "z_top")):
        outline = ([0, 0, sl["x_crest"], sl["x_toe"], sl["x_front"], sl["x_front"], 0],
                   [0, sl["z_top"], sl["z_top"], sl["z_base"], sl["z_base"], 0, 0])
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    im = axes[0].imshow(speed, origin="lower", extent=extent, cmap="viridis", aspect="equal")
    fig.colorbar(im, ax=axes[0], label="superficial speed |eps u| [m/s]", shrink=0.8)
    norm = np.where(speed > 0, speed, 1)
    axes[0].quiver(xc, zc, sx / norm, sz / norm, color="w", scale=40, width=0.003)
    axes[0].set_title("flow: speed and direction")
    im = axes[1].imshow(a["dynamic_pressure"][:, j, :], origin="lower", extent=extent, cmap="coolwarm", aspect="equal")
    fig.colorbar(im, ax=axes[1], label="dynamic pressure p_d [Pa]", shrink=0.8)
    axes[1].set_title("dynamic pressure (hydrostatic part removed)")
    for ax in axes:
        if outline:
            ax.plot(outline[0], outline[1], "k-", lw=1.2)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
    fig.suptitle(f"{case}: the developed flow around the frozen slope at 1 g "
                 f"({number(flow, 'developed_time') or 0:.3g} s of fluid time, {'steady' if flow.get('steady') else 'not steady'})")
    save(fig, os.path.join(out, "flow.png"))
    return True


def plot_ergun(run, out, summary, case):
    """The Ergun test (seed Figure 3): pressure drop against superficial velocity, with the Ergun equation for the
    bed's measured porosity, Ergun per cell column (the bed's void-fraction field) and the drag law per cell column."""
    import matplotlib.pyplot as plt
    import numpy as np
    rows = read_csv(os.path.join(run, "ergun.csv"))
    if not rows or rows.get("superficial_velocity") is None or rows["superficial_velocity"].size == 0:
        return False
    u = 1e3 * rows["superficial_velocity"]
    order = np.argsort(u)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.plot(u[order], rows["ergun_pressure_drop"][order], "k-", label="Ergun, bed porosity %.3f" % rows["bed_porosity"][0])
    ax.plot(u[order], rows["ergun_columns_pressure_drop"][order], "k--", label="Ergun per cell column")
    ax.plot(u[order], rows["law_columns_pressure_drop"][order], "b:", label="drag law per cell column")
    ax.plot(u[order], rows["pressure_drop"][order], "ro", label="CFD-DEM (%s)" % ((summary or {}).get("ergun", {}).get("drag", "")))
    ax.set_xlabel("superficial velocity [mm/s]")
    ax.set_ylabel("pressure drop between the planes [Pa]")
    ax.set_title(f"{case}: Ergun test (seed Fig. 3)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, os.path.join(out, "ergun.png"))
    return True


def plot_direct_shear(run, out, summary, case):
    """The direct shear test of a joint: each test's shear stress against the upper grip's travel, and the
    envelopes (peaks against the normal stress at the peak, residuals against theirs) with their fitted lines."""
    import matplotlib.pyplot as plt
    import numpy as np
    rows = read_csv(os.path.join(run, "direct_shear.csv"))
    if not rows or rows.get("test") is None or rows["test"].size == 0:
        return False
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 5.2))
    for k in np.unique(rows["test"]):
        m = rows["test"] == k
        left.plot(1e6 * rows["shear_displacement"][m], rows["shear_stress"][m] / 1e3, lw=1.4,
                  label="normal stress %.4g kPa" % (rows["normal_stress_target"][m][0] / 1e3))
    left.set_xlabel("shear displacement of the upper grip [um]")
    left.set_ylabel("shear stress on the joint [kPa]")
    left.set_title(f"{case}: direct shear curves")
    left.grid(True, alpha=0.3)
    left.legend()
    s = summary or {}
    tests = s.get("direct_shear_tests") or []
    if tests:
        sp = np.array([t["normal_stress_at_peak"] for t in tests]) / 1e3
        tp = np.array([t["peak_shear_stress"] for t in tests]) / 1e3
        sr = np.array([t["residual_normal_stress"] for t in tests]) / 1e3
        tr = np.array([t["residual_shear_stress"] for t in tests]) / 1e3
        right.plot(sp, tp, "ro", label="peaks")
        right.plot(sr, tr, "bs", label="residuals")
        x = np.linspace(0, 1.05 * max(sp.max(), sr.max()), 50)
        if "joint_friction_angle" in s:
            right.plot(x, s["joint_cohesion"] / 1e3 + x * math.tan(math.radians(s["joint_friction_angle"])), "r-",
                       label="peak: c %.3g kPa, phi %.2f deg" % (s["joint_cohesion"] / 1e3, s["joint_friction_angle"]))
            right.plot(x, s["joint_residual_cohesion"] / 1e3 + x * math.tan(math.radians(s["joint_residual_friction_angle"])),
                       "b--", label="residual: c %.2g kPa, phi %.2f deg" % (s["joint_residual_cohesion"] / 1e3,
                                                                         s["joint_residual_friction_angle"]))
        micro = s.get("joint_micro") or {}
        if micro and "joint_bonded_area_fraction" in s:
            # Every bonded row at its strength at once, c A_b + F_n tan(phi_b): the peak's upper bound.
            c_all = micro["cohesion"] * s["joint_bonded_area_fraction"] / 1e3
            right.plot(x, c_all + x * math.tan(math.radians(micro["bonded_friction_angle"])), "k:",
                       label="every bond at once: c A_b/A %.3g kPa, phi_b %.3g deg" % (c_all, micro["bonded_friction_angle"]))
    right.set_xlabel("normal stress [kPa]")
    right.set_ylabel("shear stress [kPa]")
    right.set_title("Mohr-Coulomb envelopes")
    right.set_xlim(left=0)
    right.set_ylim(bottom=0)
    right.grid(True, alpha=0.3)
    right.legend()
    save(fig, os.path.join(out, "direct_shear.png"))
    return True


def main(argv=None):
    parser = argparse.ArgumentParser(description="Plots of one Topple run directory.")
    parser.add_argument("run_dir", help="the run directory (holds series.csv, particles.csv)")
    parser.add_argument("--color", choices=("auto", "speed", "band"), default="auto",
                        help="colour of the balls in particles.png: speed, id band, or auto "
                             "(id band from 200 balls up, else speed)")
    args = parser.parse_args(argv)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
        import numpy  # noqa: F401
    except Exception as e:  # no plotting stack: say so, do not fail the run
        warn(f"matplotlib/numpy not available ({e}); no plots written")
        return 0

    run = args.run_dir
    if not os.path.isdir(run):
        warn(f"{run} is not a directory; no plots written")
        return 0
    out = os.path.join(run, "plots")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        warn(f"cannot create {out}: {e}")
        return 0

    series_path = os.path.join(run, "series.csv")
    series = None
    if os.path.exists(series_path):
        try:
            series = read_csv(series_path)
        except Exception as e:
            warn(f"cannot read {series_path}: {e}")
    else:
        warn(f"{series_path} not found; no time series plots")
    written = []
    if series:
        for name, plot in (("energies", plot_energies), ("unbalanced", plot_unbalanced), ("walls", plot_walls),
                           ("contacts", plot_contacts)):
            try:
                if plot(series, out):
                    written.append(name)
            except Exception as e:
                warn(f"{name}.png failed: {type(e).__name__}: {e}")
    particles_path = os.path.join(run, "particles.csv")
    if os.path.exists(particles_path):
        try:
            if plot_particles(particles_path, out, args.color):
                written.append("particles")
        except Exception as e:
            warn(f"particles.png failed: {type(e).__name__}: {e}")
    summary = read_summary(run)
    case = case_name(run, summary)
    if series:
        try:
            if plot_cracks(series, out, case):
                written.append("cracks")
        except Exception as e:
            warn(f"cracks.png failed: {type(e).__name__}: {e}")
    curve_path = os.path.join(run, "stress_strain.csv")
    if os.path.exists(curve_path):
        try:
            if plot_stress_strain(curve_path, out, summary, case):
                written.append("stress_strain")
        except Exception as e:
            warn(f"stress_strain.png failed: {type(e).__name__}: {e}")
    if os.path.exists(os.path.join(run, "cracks.csv")) and os.path.exists(particles_path):
        try:
            if plot_specimen(run, out, summary, case):
                written.append("specimen")
        except Exception as e:
            warn(f"specimen.png failed: {type(e).__name__}: {e}")
    if os.path.exists(os.path.join(run, "stages.csv")):
        for name, plot in (("slope_gauges", plot_slope_gauges), ("slope_stages", plot_slope_stages),
                           ("slope", plot_slope)):
            try:
                if plot(run, out, summary, case):
                    written.append(name)
            except Exception as e:
                warn(f"{name}.png failed: {type(e).__name__}: {e}")
    try:
        if plot_flow(run, out, summary, case):
            written.append("flow")
    except Exception as e:
        warn(f"flow.png failed: {type(e).__name__}: {e}")
    try:
        if plot_fluid(run, out, summary, case):
            written.append("fluid")
    except Exception as e:
        warn(f"fluid.png failed: {type(e).__name__}: {e}")
    # The scenarios' own plots, each where its table is in the run directory.
    for table, plot, name in (("direct_shear.csv", plot_direct_shear, "direct_shear"), ("ergun.csv", plot_ergun, "ergun"),
                              ("heap_profile.csv", plot_heap, "heap")):
        if not os.path.exists(os.path.join(run, table)):
            continue
        try:
            if plot(run, out, summary, case):
                written.append(name)
        except Exception as e:
            warn(f"{name}.png failed: {type(e).__name__}: {e}")
    if written:
        print(f"plots written to {out}: " + ", ".join(f"{w}.png" for w in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
