# Fig. 7 of the paper: depth against the step and damped-sinusoid reference (etsdre
# reproduce-paper, in the fig7/ run folder).
# gnuplot -c fig7_tracking.gp OUTPUT TRAJECTORY_CSV TITLE Z_COLUMN REF_COLUMN
#   OUTPUT        the PNG to write
#   TRAJECTORY_CSV  trajectory.csv of the Fig. 7 run
#   TITLE         plot title (printed as written: noenhanced)
#   Z_COLUMN      1-based column of the depth z, REF_COLUMN of its reference ref_z
set terminal pngcairo size 900,500 noenhanced font 'Sans,10'
set datafile separator ','
set key outside right top
set grid
set xlabel 't [s]'
z = int(ARG4)
ref = int(ARG5)
set output ARG1
set title ARG3 noenhanced
set ylabel 'depth z [m]'
plot ARG2 using 1:z skip 1 with lines lw 2 title 'z' noenhanced, \
     '' using 1:ref skip 1 with lines dt 2 lw 2 title 'z reference' noenhanced
