#!/usr/bin/python3
"""Draws the figures of one Spinner study run.

usage: plot_study.py DIR [--out OUT_DIR]

DIR is a study's --out directory: results.json plus CSV time series (first row a header, first
column the x axis, by convention time `t` in seconds). Writes PNGs into OUT_DIR (default DIR):

* by default one figure per CSV, `<name>.png`: every column against the first one;
* if results.json has "figures", exactly those instead. Each entry:
      {"file": "x.png", "csv": "a.csv", "x": "t", "y": ["col1", "col2"],
       "title": "...", "xlabel": "...", "ylabel": "...", "logx": false, "logy": false}
  with only file, csv and y required (x defaults to "t", title to the study name, labels to
  the column names); an optional "kind" says how the columns are drawn:
  - "line" (the default when "kind" is missing): each y column against x;
  - "xy": y lists columns in pairs [x1, y1, x2, y2, ...], each pair one trace in the plane
    (e.g. a reference and a flown path), drawn with equal axis scaling; rows with a gap in
    a pair are left out, so traces of different lengths can share a CSV; x is ignored;
  - "map": as "xy", but the first pair is a point cloud (a map's top view) drawn as small grey
    dots under the traces of the other pairs;
  - "violin": each y column is one distribution (e.g. the errors of one trial), drawn as a
    violin with its mean as a white point and +/-1 standard deviation as a black bar; x and
    logx are ignored, gaps left out;
  - "scatter": each y column against x as points (e.g. a sweep's figure against a swept key);
    rows with a gap are left out;
  - "cdf": each y column's empirical distribution function (the fraction of rows at or below
    each value, e.g. a sweep's figure over its cases); x is ignored, gaps left out;
* or an entry with "series" instead of "csv"/"x"/"y": several lines, each with its own x,
  drawn with markers (e.g. a work-precision figure, error against cost, log-log):
      {"file": "wp.png", "series": [{"csv": "a.csv", "x": "rhs_evals", "y": "error",
        "label": "cvode-bdf", "where": {"method_id": 2}}, ...],
       "title": "...", "xlabel": "...", "ylabel": "...", "logx": true, "logy": true}
  Each series needs csv, x and y; "label" defaults to y, and "where" keeps only the rows whose
  columns equal the given numbers. Rows keep their order in the CSV; gaps (nan) and, on a log
  axis, values <= 0 are left out. A series with no rows left is skipped.

A CSV may hold text columns (a sweep's status, folder and command); a figure that draws one
is an error naming its first non-number.

Axis labels come from the header: a unit suffix becomes a unit (`x_m` -> "x [m]",
`yaw_rate_rad_s` -> "yaw rate [rad/s]"). Empty cells and `nan` are gaps. Runs headless (Agg).
Needs matplotlib: on Debian `apt-get install python3-matplotlib`, and run it with
/usr/bin/python3 (a pyenv python3 earlier on PATH will not see the Debian package).

Exit status: 0 on success, 2 for a bad command line or a missing directory, 1 for bad data
(unreadable CSV, unknown column, malformed figure entry, unknown kind, odd "xy" columns,
a violin column with no values).
"""

import argparse
import csv
import json
import math
import os
import sys

PROG = "plot_study.py"

# Column-name suffix -> unit, longest first so `_rad_s` wins over `_s`.
UNITS = [
    ("_rad_s2", "rad/s²"), ("_rad_s", "rad/s"), ("_m_s2", "m/s²"), ("_m_s", "m/s"),
    ("_rpm", "rev/min"), ("_rad", "rad"), ("_deg", "deg"), ("_mm", "mm"), ("_m", "m"),
    ("_ms", "ms"), ("_us", "µs"), ("_s", "s"), ("_hz", "Hz"), ("_n", "N"), ("_nm", "N m"),
    ("_kg", "kg"), ("_pct", "%"),
]


MARKERS = ["o", "s", "^", "v", "D", "x", "+", "*", "P", "X", "<", ">"]

KINDS = ("line", "xy", "map", "violin", "scatter", "cdf")


class DataError(Exception):
    """Bad input data; the message names the file and what is wrong."""


class TextColumn(list):
    """A CSV column with a cell that is not a number: an error once a figure draws it."""

    def __init__(self, error):
        super().__init__()
        self.error = error


def fail(message, status):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(status)


def import_pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail(f"matplotlib is not available to {sys.executable}; "
             "install python3-matplotlib; run with /usr/bin/python3", 2)
    return plt


def split_unit(name):
    """'yaw_rate_rad_s' -> ('yaw rate', 'rad/s'); 't' -> ('t', 's'); 'x' -> ('x', None)."""
    if name == "t":
        return "t", "s"
    lower = name.lower()
    for suffix, unit in UNITS:
        if lower.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)].replace("_", " "), unit
    return name.replace("_", " "), None


def axis_label(name):
    quantity, unit = split_unit(name)
    return f"{quantity} [{unit}]" if unit else quantity


def y_label(columns):
    if len(columns) == 1:
        return axis_label(columns[0])
    units = {split_unit(c)[1] for c in columns}
    if len(units) == 1 and None not in units:
        return f"[{units.pop()}]"
    return "value"


def read_csv(path):
    """Returns (header, {column: [float]}) with nan for empty cells."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise DataError(f"cannot read {path}: {e.strerror}")
    if not rows:
        raise DataError(f"{path}: empty file (expected a header row)")
    header = [h.strip() for h in rows[0]]
    if not header or any(not h for h in header):
        raise DataError(f"{path}:1: empty column name in the header")
    if len(set(header)) != len(header):
        raise DataError(f"{path}:1: duplicate column names in the header")
    columns = {h: [] for h in header}
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise DataError(f"{path}:{line}: {len(row)} values, the header has {len(header)}")
        for name, cell in zip(header, row):
            if isinstance(columns[name], TextColumn):
                continue
            cell = cell.strip()
            try:
                columns[name].append(float(cell) if cell else math.nan)
            except ValueError:
                columns[name] = TextColumn(f"{path}:{line}: column '{name}': '{cell}' is not a number")
    return header, columns


def load_results(directory):
    path = os.path.join(directory, "results.json")
    if not os.path.exists(path):
        print(f"{PROG}: warning: no results.json in {directory}; using the directory name",
              file=sys.stderr)
        return {}
    try:
        with open(path) as f:
            results = json.load(f)
    except (OSError, ValueError) as e:
        raise DataError(f"cannot read {path}: {e}")
    if not isinstance(results, dict):
        raise DataError(f"{path}: expected a JSON object")
    return results


def draw(plt, out_path, x_values, series, title, xlabel, ylabel, logx=False, logy=False,
         markers=False):
    """series: [(label, y)] against x_values, or with markers [(label, x, y)]."""
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    for i, entry in enumerate(series):
        if markers:  # 10 colours, then dashed: every line stays distinguishable
            name, xs, values = entry
            ax.plot(xs, values, marker=MARKERS[i % len(MARKERS)], linestyle="-" if i < 10 else "--",
                    label=name, linewidth=1.2, markersize=4)
        else:
            name, values = entry
            ax.plot(x_values, values, label=name, linewidth=1.2)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    if markers and len(series) > 1:  # many lines: the legend goes beside the axes
        fig.set_size_inches(10, 5)
        ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    elif len(series) > 1:
        ax.legend(fontsize="small", ncol=2 if len(series) > 6 else 1)
    fig.tight_layout()
    fig.savefig(out_path)
    plt.close(fig)


def default_figures(directory):
    names = sorted(n for n in os.listdir(directory)
                   if n.endswith(".csv") and os.path.isfile(os.path.join(directory, n)))
    for name in names:
        stem = name[: -len(".csv")]
        yield {"file": stem + ".png", "csv": name, "default": True}


SERIES_FIGURE_KEYS = {"file", "series", "title", "xlabel", "ylabel", "logx", "logy"}
SERIES_KEYS = {"csv", "x", "y", "label", "where"}


def check_series_figure(entry, where):
    if not isinstance(entry.get("file"), str) or not entry["file"]:
        raise DataError(f"{where}: 'file' must be a non-empty string")
    if not entry["file"].endswith(".png") or os.path.basename(entry["file"]) != entry["file"]:
        raise DataError(f"{where}: 'file' must be a plain name ending in .png")
    unknown = sorted(set(entry) - SERIES_FIGURE_KEYS)
    if unknown:
        raise DataError(f"{where} ({entry['file']}): unknown key '{unknown[0]}'")
    series = entry["series"]
    if not isinstance(series, list) or not series:
        raise DataError(f"{where} ({entry['file']}): 'series' must be a non-empty list")
    for i, item in enumerate(series):
        at = f"{where} ({entry['file']}) series[{i}]"
        if not isinstance(item, dict):
            raise DataError(f"{at}: expected an object")
        for key in ("csv", "x", "y"):
            if not isinstance(item.get(key), str) or not item[key]:
                raise DataError(f"{at}: '{key}' must be a non-empty string")
        unknown = sorted(set(item) - SERIES_KEYS)
        if unknown:
            raise DataError(f"{at}: unknown key '{unknown[0]}'")
        if "label" in item and not isinstance(item["label"], str):
            raise DataError(f"{at}: 'label' must be a string")
        filt = item.get("where", {})
        if not isinstance(filt, dict) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in filt.values()):
            raise DataError(f"{at}: 'where' must map column names to numbers")
    return dict(entry)


def check_figure(entry, index):
    where = f"results.json figures[{index}]"
    if not isinstance(entry, dict):
        raise DataError(f"{where}: expected an object")
    if "series" in entry:
        return check_series_figure(entry, where)
    for key in ("file", "csv"):
        if not isinstance(entry.get(key), str) or not entry[key]:
            raise DataError(f"{where}: '{key}' must be a non-empty string")
    if not entry["file"].endswith(".png") or os.path.basename(entry["file"]) != entry["file"]:
        raise DataError(f"{where}: 'file' must be a plain name ending in .png")
    y = entry.get("y")
    if isinstance(y, str):
        y = [y]
    if not isinstance(y, list) or not y or not all(isinstance(c, str) for c in y):
        raise DataError(f"{where} ({entry['file']}): 'y' must be a non-empty list of column names")
    known = {"file", "kind", "csv", "x", "y", "title", "xlabel", "ylabel", "logx", "logy"}
    unknown = sorted(set(entry) - known)
    if unknown:
        raise DataError(f"{where} ({entry['file']}): unknown key '{unknown[0]}'")
    kind = entry.get("kind", "line")
    if kind not in KINDS:
        raise DataError(f"{where} ({entry['file']}): unknown kind {kind!r} "
                        f"(expected {', '.join(KINDS)})")
    if kind in ("xy", "map") and len(y) % 2:
        raise DataError(f"{where} ({entry['file']}): kind 'xy' needs y columns in pairs "
                        f"[x1, y1, x2, y2, ...]; got {len(y)} columns")
    return dict(entry, y=y, kind=kind)


def plot(directory, out_dir):
    results = load_results(directory)
    study = str(results.get("study") or os.path.basename(os.path.normpath(directory)))
    figures = results.get("figures")
    if figures is not None:
        if not isinstance(figures, list):
            raise DataError("results.json: 'figures' must be a list")
        figures = [check_figure(f, i) for i, f in enumerate(figures)]
    else:
        figures = list(default_figures(directory))
        if not figures:
            print(f"{PROG}: warning: no CSV files in {directory}; nothing to plot",
                  file=sys.stderr)
    plt = import_pyplot()
    os.makedirs(out_dir, exist_ok=True)
    cache = {}
    written = []
    for fig in figures:
        if "series" in fig:
            written.append(plot_series(plt, directory, out_dir, study, fig, cache))
            continue
        csv_path = os.path.join(directory, fig["csv"])
        if not os.path.isfile(csv_path):
            raise DataError(f"figure {fig['file']}: no CSV '{fig['csv']}' in {directory}")
        if csv_path not in cache:
            cache[csv_path] = read_csv(csv_path)
        header, columns = cache[csv_path]
        if fig.get("kind") in ("xy", "map", "violin", "scatter", "cdf"):
            written.append(plot_columns(plt, out_dir, study, fig, header, columns))
            continue
        x = fig.get("x") or header[0]
        y = fig.get("y") or header[1:]
        if not y:
            raise DataError(f"{csv_path}: only one column; nothing to plot against '{x}'")
        check_columns(fig, header, columns, [x] + list(y))
        title = fig.get("title") or (f"{study}: {fig['csv'][:-len('.csv')]}"
                                     if fig.get("default") else study)
        out_path = os.path.join(out_dir, fig["file"])
        draw(plt, out_path, columns[x], [(c, columns[c]) for c in y], title,
             fig.get("xlabel") or axis_label(x), fig.get("ylabel") or y_label(y),
             bool(fig.get("logx")), bool(fig.get("logy")))
        written.append(out_path)
    return written


def check_columns(fig, header, columns, names):
    for column in names:
        if column not in columns:
            raise DataError(f"figure {fig['file']}: no column '{column}' in {fig['csv']} "
                            f"(columns: {', '.join(header)})")
        if isinstance(columns[column], TextColumn):
            raise DataError(columns[column].error)


def shared_label(columns):
    """An axis label for several columns: 'ref_x_m', 'flown_x_m' -> 'x [m]' (their common
    trailing words, if those are a quantity with a unit), else as y_label()."""
    if len(set(columns)) == 1:
        return axis_label(columns[0])
    first = columns[0]
    for i, char in enumerate(first):
        if char != "_":
            continue
        suffix = first[i + 1:]
        if suffix and all(c.endswith("_" + suffix) for c in columns):
            quantity, unit = split_unit(suffix)
            if unit is not None and suffix != "t":
                return f"{quantity} [{unit}]"
            break
    return y_label(columns)


def trace_label(x, y):
    """'ref_x_m', 'ref_y_m' -> 'ref'; with no common prefix 'y vs x'."""
    prefix = os.path.commonprefix([x, y]).rstrip("_")
    return prefix if prefix else f"{y} vs {x}"


def plot_columns(plt, out_dir, study, fig, header, columns):
    """An "xy" (traces in the plane), "violin" (one distribution per column), "scatter" (points
    against x) or "cdf" (each column's distribution function) figure."""
    y = fig["y"]
    check_columns(fig, header, columns, y)
    logx = bool(fig.get("logx")) and fig["kind"] in ("xy", "map", "scatter", "cdf")
    logy = bool(fig.get("logy"))
    out_path = os.path.join(out_dir, fig["file"])
    figure, ax = plt.subplots(figsize=(8, 4.5) if fig["kind"] == "violin" else (7, 6), dpi=120)
    if fig["kind"] == "scatter":
        x = fig.get("x") or header[0]
        check_columns(fig, header, columns, [x])
        for i, column in enumerate(y):
            pts = [(a, b) for a, b in zip(columns[x], columns[column])
                   if not (math.isnan(a) or math.isnan(b) or (logx and a <= 0) or (logy and b <= 0))]
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=14, marker=MARKERS[i % len(MARKERS)],
                       label=column)
        xlabel = fig.get("xlabel") or axis_label(x)
        ylabel = fig.get("ylabel") or y_label(y)
        if len(y) > 1:
            ax.legend(fontsize="small")
    elif fig["kind"] == "cdf":
        for column in y:
            values = sorted(v for v in columns[column] if not math.isnan(v) and not (logx and v <= 0))
            if not values:
                raise DataError(f"figure {fig['file']}: column '{column}' in {fig['csv']} has no "
                                "values to draw a distribution of")
            n = len(values)
            ax.step(values, [(i + 1) / n for i in range(n)], where="post", label=column, linewidth=1.2)
        xlabel = fig.get("xlabel") or y_label(y)
        ylabel = fig.get("ylabel") or "fraction"
        ax.set_ylim(0, 1.02)
        if len(y) > 1:
            ax.legend(fontsize="small")
    elif fig["kind"] in ("xy", "map"):
        traces = 0
        for i in range(0, len(y), 2):
            if fig["kind"] == "map" and i == 0:
                pts = [(a, b) for a, b in zip(columns[y[0]], columns[y[1]])
                       if not (math.isnan(a) or math.isnan(b))]
                if pts:
                    ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=0.3, c="0.6",
                               linewidths=0, label="map", rasterized=True)
                continue
            xs, ys = [], []
            for a, b in zip(columns[y[i]], columns[y[i + 1]]):
                if math.isnan(a) or math.isnan(b) or (logx and a <= 0) or (logy and b <= 0):
                    continue
                xs.append(a)
                ys.append(b)
            if xs:  # a pair with no rows left is skipped
                ax.plot(xs, ys, label=trace_label(y[i], y[i + 1]), linewidth=1.2,
                        linestyle="-" if i // 2 < 10 else "--")
                traces += 1
        ax.set_aspect("equal", adjustable="datalim")
        xlabel = fig.get("xlabel") or shared_label(y[0::2])
        ylabel = fig.get("ylabel") or shared_label(y[1::2])
        if traces > 1:
            ax.legend(fontsize="small")
    else:
        data = []
        for column in y:
            values = [v for v in columns[column] if not math.isnan(v) and not (logy and v <= 0)]
            if not values:
                raise DataError(f"figure {fig['file']}: column '{column}' in {fig['csv']} has no "
                                "values to draw a violin of")
            data.append(values)
        positions = list(range(1, len(y) + 1))
        ax.violinplot(data, positions=positions, showextrema=False, widths=0.8)
        means = [sum(v) / len(v) for v in data]
        stds = [math.sqrt(sum((a - m) ** 2 for a in v) / len(v)) for v, m in zip(data, means)]
        ax.vlines(positions, [m - s for m, s in zip(means, stds)],
                  [m + s for m, s in zip(means, stds)], color="black", linewidth=5, zorder=2)
        ax.scatter(positions, means, color="white", s=20, zorder=3)
        units = {split_unit(c)[1] for c in y}
        same = len(units) == 1
        ax.set_xticks(positions)
        ax.set_xticklabels([split_unit(c)[0] if same else axis_label(c) for c in y],
                           rotation=45 if len(y) > 8 else 0)
        xlabel = fig.get("xlabel") or ""
        ylabel = fig.get("ylabel") or y_label(y)
    ax.set_title(fig.get("title") or study)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(out_path)
    plt.close(figure)
    return out_path


def load_csv(directory, name, cache):
    csv_path = os.path.join(directory, name)
    if not os.path.isfile(csv_path):
        raise DataError(f"no CSV '{name}' in {directory}")
    if csv_path not in cache:
        cache[csv_path] = read_csv(csv_path)
    return csv_path, cache[csv_path]


def plot_series(plt, directory, out_dir, study, fig, cache):
    """A figure of several (x, y) lines, each from its own CSV columns and row filter."""
    logx, logy = bool(fig.get("logx")), bool(fig.get("logy"))
    lines = []
    for item in fig["series"]:
        csv_path, (header, columns) = load_csv(directory, item["csv"], cache)
        filt = item.get("where", {})
        for column in [item["x"], item["y"]] + list(filt):
            if column not in columns:
                raise DataError(f"figure {fig['file']}: no column '{column}' in {item['csv']} "
                                f"(columns: {', '.join(header)})")
        xs, ys = [], []
        for k, (x, y) in enumerate(zip(columns[item["x"]], columns[item["y"]])):
            if any(columns[c][k] != v for c, v in filt.items()):
                continue
            if math.isnan(x) or math.isnan(y) or (logx and x <= 0) or (logy and y <= 0):
                continue
            xs.append(x)
            ys.append(y)
        if xs:
            lines.append((item.get("label") or item["y"], xs, ys))
    first = fig["series"][0]
    out_path = os.path.join(out_dir, fig["file"])
    draw(plt, out_path, None, lines, fig.get("title") or study,
         fig.get("xlabel") or axis_label(first["x"]), fig.get("ylabel") or axis_label(first["y"]),
         logx, logy, markers=True)
    return out_path


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog=PROG, description="Draws the figures of a Spinner study run (see the file comment).")
    parser.add_argument("dir", help="the study's --out directory (results.json and *.csv)")
    parser.add_argument("--out", help="where to write the PNGs (default: DIR)")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.dir):
        fail(f"no such directory: {args.dir}", 2)
    try:
        for path in plot(args.dir, args.out or args.dir):
            print(path)
    except DataError as e:
        fail(str(e), 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
