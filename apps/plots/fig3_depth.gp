# Fig. 3 of the paper: ROV depth and its desired trajectory (etsdre reproduce-paper).
# gnuplot -c fig3_depth.gp OUTPUT SIGMA1_CSV SIGMA035_CSV PERIODIC_CSV Z_COLUMN REF_COLUMN
#   OUTPUT        the PNG to write
#   *_CSV         trajectory.csv of the sigma = 1, sigma = 0.35 and periodic runs
#   Z_COLUMN      1-based column of the depth z, REF_COLUMN of its reference ref_z
set terminal pngcairo size 900,500 noenhanced font 'Sans,10'
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
z = int(ARG5)
ref = int(ARG6)
set output ARG1
set title 'Fig. 3: ROV depth and its desired trajectory'
set ylabel 'depth z [m]'
plot ARG2 using 1:z skip 1 with lines lw 2 title 'sigma = 1', \
     ARG3 using 1:z skip 1 with lines lw 2 title 'sigma = 0.35', \
     ARG4 using 1:z skip 1 with lines lw 2 dt 3 lc rgb 'gray40' title 'periodic', \
     ARG2 using 1:ref skip 1 with lines dt 2 lw 2 lc rgb 'black' title 'reference'
