# Fig. 5 of the paper: the triggering condition eta (11) at the samples, transmissions marked,
# the threshold eta = 0 of the static rule dashed (etsdre reproduce-paper).
# gnuplot -c fig5_eta.gp OUTPUT SAMPLES_CSV
#   OUTPUT        the PNG to write
#   SAMPLES_CSV   samples.csv of the sigma = 0.35 run (t, eta, transmitted, ...)
# The y range is the paper's [-0.5, 0.5]; samples outside it are drawn at its edge as triangles
# and counted in the title.
set terminal pngcairo size 900,500 noenhanced font 'Sans,10'
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
lo = -0.5
hi = 0.5
stats ARG2 using ($2 > hi ? 1 : 0) skip 1 nooutput
above = int(STATS_sum)
stats ARG2 using ($2 < lo ? 1 : 0) skip 1 nooutput
below = int(STATS_sum)
set output ARG1
set title sprintf("Fig. 5: triggering condition eta (11), sigma = 0.35; transmissions marked\n%d samples above and %d below the range, drawn at its edge", above, below)
set ylabel 'eta'
set yrange [lo:hi]
edge = 0.97
plot ARG2 using 1:2 skip 1 with impulses lw 1 title 'eta(iT)', \
     '' using 1:($3 > 0 ? $2 : 1/0) skip 1 with points pt 7 ps 0.6 lc rgb 'red' \
        title 'transmitted (eta >= 0)', \
     '' using 1:($2 > hi ? edge * hi : 1/0) skip 1 with points pt 9 ps 1.4 lc rgb 'black' \
        title 'above the range', \
     '' using 1:($2 < lo ? edge * lo : 1/0) skip 1 with points pt 11 ps 1.4 lc rgb 'black' \
        title 'below the range', \
     0 with lines dt 2 lw 1.5 lc rgb 'black' title 'threshold eta = 0'
