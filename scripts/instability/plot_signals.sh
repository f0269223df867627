#!/usr/bin/env bash
# Fig. 2 layout of one run (gnuplot): y - y0, wake h - h0 (and the rear-corner trace), theta and
# the heap S_h against x / l.   Usage: plot_signals.sh RUN_DIR OUT.png [TITLE]
set -euo pipefail
run=$1; out=$2; title=${3:-$(basename "$run")}
l=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['slider_length_mm'])" "$run/summary.json")
sum=$(python3 -c "
import json,sys; s=json.load(open(sys.argv[1]))
f=lambda v: 'n/a' if v is None else '%.3g'%v
print('periodicity %s, lambda/l %s, a/l %s, cycles %s, rms/floor %s, spatula %s' % (f(s['periodicity']), f(s['lambda_over_l']), f(s['a_over_l']), s['cycles'], f(s['rms_over_floor']), f(s['spatula_contact_fraction'])))" "$run/summary.json")
gnuplot <<GP
set terminal pngcairo size 1000,900 font ",10"
set output "$out"
set datafile separator ","
set multiplot layout 4,1 title "$title\n$sum"
set key top left
set grid
set lmargin 10
set ylabel "y - y0 (mm)"
plot "$run/signals.csv" using (column("x_mm")/$l):(column("y_minus_y0_mm")) with lines lw 1 title ""
set ylabel "h - h0 (mm)"
plot "$run/topography.csv" using (column("x_mm")/$l):(column("h_minus_h0_mm")) with lines lw 1.5 title "wake", \
     "$run/signals.csv" using (column("x_mm")/$l):(column("h_rear_minus_h0_mm")) with lines lw 1 lc rgb "#999999" title "rear corner"
set ylabel "theta (deg)"
plot "$run/signals.csv" using (column("x_mm")/$l):(column("theta_deg")) with lines lw 1 title ""
set ylabel "S_h (grains)"
set xlabel "x / l"
plot "$run/signals.csv" using (column("x_mm")/$l):(column("heap_grains")) with lines lw 1 title "", \
     "$run/signals.csv" using (column("x_mm")/$l):(column("touching_front")) with lines lw 1 lc rgb "#cc0000" title "spatula disks touching"
unset multiplot
GP
echo "$out"
