#!/usr/bin/env bash
# The trade-off of rest_level's min_rate on every static recording (scripts/static-recordings.sh):
# for min_rate = 0.25, 0.5, 1 and 2 times the prior's std, the share kept of constant rates of
# 0.5, 1 and 2 sigma (each the mean of its two signs), the rest std ratio, the false alarms per
# hour on the recording alone and the mixed scenario's angle error against raw's, each the mean
# over the recording's axes
# (`driftflow motion --sweep-min-rate`). Extra arguments go to `driftflow motion`.
# docs/MOTION.md shows its output. With --plot FILE.svg first, also draws the share kept of a
# 1-sigma rate and the rest ratio against min_rate, one line per recording
# (docs/motion/min-rate-all.svg).
#
#   bash scripts/min-rate.sh [--plot FILE.svg] [driftflow motion options]
set -euo pipefail
plot=""
if [ "${1:-}" = --plot ]; then
  plot=$(realpath -m "${2:?--plot needs a file}")  # before the cd below: as the caller meant it
  shift 2
fi
cd "$(dirname "$0")/.."
# shellcheck source=scripts/static-recordings.sh
source scripts/static-recordings.sh
factors=0.25,0.5,1,2
printf '%-28s %8s %8s %8s %8s %7s %9s %8s\n' "recording (mean of axes)" "min_rate" "0.5 sd" \
  "1 sd" "2 sd" "rest" "alarms/h" "angle"
# One recording: its file, a label, the columns, then options for all its axes.
recording() {
  local file=$1 label=$2 columns=$3
  shift 3
  local n=0
  for c in $columns; do
    "$tool" motion "$file" --column "$c" --sweep-min-rate "$factors" --json "$work/s$n.json" \
      "$@" >/dev/null
    n=$((n + 1))
  done
  python3 -c 'import json, sys
label, files = sys.argv[1], sys.argv[2:]
sweeps = [json.load(open(f))["min_rate_sweep"] for f in files]
for i, row in enumerate(sweeps[0]):
    rows = [s[i] for s in sweeps]
    mean = lambda f: sum(map(f, rows)) / len(rows)
    print("%-28s %7.3gs %7.1f%% %7.1f%% %7.1f%% %7.3g %9.3g %8.3g" % (
        label, row["factor"], *(100 * mean(lambda r, k=k: r["kept"][k]) for k in range(3)),
        mean(lambda r: r["rest_ratio"]), mean(lambda r: r["false_alarms_per_hour"]),
        mean(lambda r: r["angle_rms_over_raw"])))
    with open(files[0].rsplit("/", 1)[0] + "/rows.txt", "a") as out:
        out.write("%s\t%g\t%g\t%g\n" % (label, row["factor"], 100 * mean(lambda r: r["kept"][1]),
                                          mean(lambda r: r["rest_ratio"])))' "$label" "$work"/s*.json
  rm -f "$work"/s*.json
}
each_static_recording 70000 "$@"
[ -n "$plot" ] || exit 0
# Two panels, one line per recording: kept of 1 sigma, and the rest ratio, against min_rate.
python3 - "$work/rows.txt" "$plot" <<'PY'
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])]
labels = list(dict.fromkeys(r[0] for r in rows))
colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"]
W, H, L, R, T, B = 900, 330, 70, 230, 40, 50  # size and margins of each panel
f_lo = min(float(r[1]) for r in rows)
f_hi = max(float(r[1]) for r in rows)
def panel(y0, title, col, lo, hi, unit):
    out = ['<text x="%d" y="%d" font-size="14">%s</text>' % (L, y0 + 22, title)]
    x_of = lambda f: L + (W - L - R) * (f - f_lo) / (f_hi - f_lo)
    y_of = lambda v: y0 + H - B - (H - T - B) * (v - lo) / (hi - lo)
    out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#888"/>' % (
        L, y0 + T, W - L - R, H - T - B))
    for f in sorted(set(float(r[1]) for r in rows)):
        out.append('<text x="%.1f" y="%d" font-size="11" text-anchor="middle">%g</text>' % (
            x_of(f), y0 + H - B + 16, f))
    for i in range(5):
        v = lo + (hi - lo) * i / 4
        out.append('<text x="%d" y="%.1f" font-size="11" text-anchor="end">%.3g</text>' % (
            L - 6, y_of(v) + 4, v))
    out.append('<text x="%d" y="%d" font-size="12" text-anchor="middle">min_rate / sigma</text>'
               % ((L + W - R) // 2, y0 + H - 12))
    out.append('<text x="14" y="%d" font-size="12" transform="rotate(-90 14 %d)" '
               'text-anchor="middle">%s</text>' % (y0 + H // 2, y0 + H // 2, unit))
    for i, lab in enumerate(labels):
        pts = [(float(r[1]), float(r[col])) for r in rows if r[0] == lab]
        c = colors[i % len(colors)]
        out.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (
            c, " ".join("%.1f,%.1f" % (x_of(f), y_of(min(max(v, lo), hi))) for f, v in pts)))
        out.append('<text x="%d" y="%d" font-size="11" fill="%s">%s</text>' % (
            W - R + 10, y0 + T + 14 + 16 * i, c, lab.replace("&", "&amp;").replace("<", "&lt;")))
    return out
kept = [float(r[2]) for r in rows]
rest = [float(r[3]) for r in rows]
body = panel(0, "kept of a 1-sigma rate for 5,000 samples (mean of axes)", 2, 0,
             max(110, max(kept)), "kept (%)")
body += panel(H, "rest std ratio (mean of axes; target: at most 0.60)", 3, 0, max(0.7, max(rest)),
              "output / raw std")
open(sys.argv[2], "w").write(
    '<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif">\n'
    % (W, 2 * H) + '<rect width="100%" height="100%" fill="white"/>\n' + "\n".join(body) +
    "\n</svg>\n")
PY
echo "wrote $plot"
