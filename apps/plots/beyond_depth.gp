# "Beyond the paper": depth of an offset-free design with a model-based hold against the
# paper-form periodic SDRE, transmission instants marked (etsdre reproduce-paper, in beyond/).
# gnuplot -c beyond_depth.gp OUTPUT DESIGN_CSV PERIODIC_CSV DESIGN_SAMPLES PERIODIC_SAMPLES Z_COLUMN REF_COLUMN
#   OUTPUT            the PNG to write
#   DESIGN_CSV        trajectory.csv of the design (rov-generator), PERIODIC_CSV of the baseline
#   *_SAMPLES         samples.csv of the two runs (column 1 t, column 3 transmitted)
#   Z_COLUMN          1-based column of the depth z, REF_COLUMN of its reference ref_z
set terminal pngcairo size 900,540 noenhanced font 'Sans,10'
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
z = int(ARG6)
ref = int(ARG7)
set output ARG1
set title 'Beyond the paper: offset-free generator hold against the paper-form periodic SDRE'
set ylabel 'depth z [m]'
set yrange [-4:0]
# Transmission instants: a row of marks per run near the top of the plot.
plot ARG2 using 1:z skip 1 with lines lw 2 lc rgb '#0060ad' title 'rov-generator', \
     ARG3 using 1:z skip 1 with lines lw 2 dt 3 lc rgb 'gray40' title 'paper-form periodic', \
     ARG2 using 1:ref skip 1 with lines dt 2 lw 1.5 lc rgb 'black' title 'reference', \
     ARG4 using 1:($3 > 0 ? -0.3 : 1/0) skip 1 with points pt 7 ps 0.7 lc rgb '#0060ad' \
       title 'rov-generator transmits', \
     ARG5 using 1:($3 > 0 ? -0.6 : 1/0) skip 1 with points pt 1 ps 0.5 lc rgb 'gray40' \
       title 'periodic transmits'
