#!/usr/bin/env python3
"""Plots of one Topple run: plot_run.py RUN_DIR [--color auto|speed|band]

Reads RUN_DIR/series.csv (columns step, time, then named columns) and writes into RUN_DIR/plots/:
  energies.png     stored energies, cumulated work and dissipation, and the energy residual vs time
  unbalanced.png   unbalanced force ratio vs time (log scale)
  walls.png        wall forces wall.<name>.fx/fy/fz vs time (walls whose force is always 0 left out)
  contacts.png     contacts per particle vs time
  particles.png    side view (x-z) of RUN_DIR/particles.csv, balls to scale, if that file exists

A plot whose columns are missing is skipped without a word; a plot that fails is reported on stderr and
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
WALL_COLUMN = re.compile(r"^wall\.(.+)\.(fx|fy|fz)$")


def warn(message):
    print(f"plot_run.py: warning: {message}", file=sys.stderr)


def read_csv(path):
    """The columns of a CSV file with a header line, as {name: numpy float array} in file order.
    Cells that are not numbers become NaN; short rows are padded with NaN."""
    import numpy as np
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            return {}
        rows = []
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
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {name: data[:, k] for k, name in enumerate(header)}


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
    spent = [(c, label) for c, label in WORK + DISSIPATED if c in series]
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
            style = "-" if c in dict(WORK) else "--"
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
    if written:
        print(f"plots written to {out}: " + ", ".join(f"{w}.png" for w in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
