# Fig. 5 of the paper: the triggering condition eta (11) at the samples, transmissions marked
# (etsdre reproduce-paper).
# gnuplot -c fig5_eta.gp OUTPUT SAMPLES_CSV
#   OUTPUT        the PNG to write
#   SAMPLES_CSV   samples.csv of the sigma = 0.35 run (t, eta, transmitted, ...)
set terminal pngcairo size 900,500 enhanced font 'Sans,10'
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
set output ARG1
set title 'Fig. 5: triggering condition eta (11), sigma = 0.35; transmissions marked'
set ylabel 'eta'
set yrange [-0.5:0.5]
plot ARG2 using 1:2 skip 1 with impulses lw 1 title 'eta(iT)', \
     '' using 1:($3 > 0 ? $2 : 1/0) skip 1 with points pt 7 ps 0.6 lc rgb 'red' \
        title 'transmitted (eta >= 0)'
