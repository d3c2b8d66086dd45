# Fig. 4 of the paper: the applied fin angle sat(u) (etsdre reproduce-paper).
# gnuplot -c fig4_fin.gp OUTPUT SIGMA1_CSV SIGMA035_CSV FIN_COLUMN
#   OUTPUT        the PNG to write
#   *_CSV         trajectory.csv of the sigma = 1 and sigma = 0.35 runs
#   FIN_COLUMN    1-based column of the applied fin angle [rad]
set terminal pngcairo size 900,500 noenhanced font 'Sans,10'
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
fin = int(ARG4)
set output ARG1
set title 'Fig. 4: fin angle sat(u)'
set ylabel 'fin angle [deg]'
set yrange [-50:50]
plot ARG2 using 1:(column(fin)*180/pi) skip 1 with lines lw 2 title 'sigma = 1', \
     ARG3 using 1:(column(fin)*180/pi) skip 1 with lines lw 2 title 'sigma = 0.35', \
     45 with lines dt 2 lc rgb 'black' title '+-45 deg', \
     -45 with lines dt 2 lc rgb 'black' notitle
